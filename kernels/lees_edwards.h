#pragma once
// The Lees–Edwards bi-periodic cell. This header holds the only code that forms a pair separation
// or a relative velocity: every kernel (forces, neighbour build, stress, analysis) calls it, so the
// image convention is written once.
//
// Cell [0, L) x [0, H); x along the flow, y across it. The image above (y + H) is shifted by
// +offset in x and moves gamma_dot * H faster in x than the cell.
#include <cmath>

namespace shearcell {

struct LeesEdwardsBox {
  double length = 1.0;      ///< L, along the flow (x), in d
  double height = 1.0;      ///< H, across the flow (y), in d
  double offset = 0.0;      ///< x shift of the image above, kept in [0, L)
  double shear_rate = 0.0;  ///< gamma_dot, in 1/t_i
  double image_velocity() const { return shear_rate * height; }  ///< x velocity of the image above
};

/// The classic sum with 1.5 x 2^52: the nearest integer to v, ties to even, for |v| < 2^51 (NaN and
/// infinities pass through). nearest_integer in the portable build; defined in every build so that
/// the tests compare it with std::nearbyint whatever the target.
inline double nearest_integer_by_shift(double v) {
  constexpr double kShift = 0x1.8p52;
  return (v + kShift) - kShift;
}

/// The nearest integer to v, ties to even, for |v| < 2^51 (here a pair's separation in cell
/// lengths, a few at most): std::nearbyint in the default rounding mode. Without SSE4.1 (the
/// portable x86-64 baseline) nearbyint is a library call, which also keeps every loop that forms a
/// separation from vectorising; there nearest_integer_by_shift rounds the same way. Only the sign
/// of a zero result can differ, which no caller can see (it multiplies a length that is then
/// subtracted).
inline double nearest_integer(double v) {
#if defined(__x86_64__) && !defined(__SSE4_1__)
  return nearest_integer_by_shift(v);
#else
  return std::nearbyint(v);
#endif
}

/// Separation of j seen from i, minimum image, and the y image index k of j that was used.
struct PairSeparation {
  double dx, dy;
  int image;  ///< j is taken from the image k cells down: (x_j - k offset, y_j - k H)
};

/// r_ij = r_j(image) - r_i. With k = round((y_j - y_i) / H), j's copy at y_j - k H, x_j - k offset
/// is the nearest in y; x is then wrapped by L. Valid for |dy| < H / 2 and |dx| < L / 2.
inline PairSeparation separation(const LeesEdwardsBox& box, double xi, double yi, double xj,
                                 double yj) {
  double dy = yj - yi;
  const double k = nearest_integer(dy / box.height);
  dy -= k * box.height;
  double dx = xj - xi - k * box.offset;
  dx -= box.length * nearest_integer(dx / box.length);
  return {dx, dy, static_cast<int>(k)};
}

/// v_j(image) - v_i for the image chosen by `separation`: the copy k cells up moves k gamma_dot H
/// faster, so removing k of them brings j's velocity to the frame of i.
inline void relative_velocity(const LeesEdwardsBox& box, int image, double vxi, double vyi,
                              double vxj, double vyj, double& dvx, double& dvy) {
  dvx = vxj - vxi - image * box.image_velocity();
  dvy = vyj - vyi;
}

/// Mean streaming velocity of the linear shear profile at height y (zero at mid-height).
inline double streaming_velocity(const LeesEdwardsBox& box, double y) {
  return box.shear_rate * (y - 0.5 * box.height);
}

/// Brings a grain back into the cell after a drift: crossing y = H shifts x by -offset and v_x by
/// -gamma_dot H (the mirror for y < 0); x is then wrapped into [0, L). Returns the y image index
/// removed (+1 crossed the top, -1 the bottom, 0 none), so callers can keep unwrapped
/// displacements.
inline int wrap_into_cell(const LeesEdwardsBox& box, double& x, double& y, double& vx) {
  int crossed = 0;
  if (y >= box.height) {
    y -= box.height;
    x -= box.offset;
    vx -= box.image_velocity();
    crossed = 1;
  } else if (y < 0.0) {
    const double lifted = y + box.height;
    if (lifted < box.height) {
      y = lifted;
      x += box.offset;
      vx += box.image_velocity();
      crossed = -1;
    } else {
      // Below 0 by less than half an ulp of H: y + H rounds to H, outside the cell. The grain is
      // at y = 0 to within round-off, in this image: no shift.
      y = 0.0;
    }
  }
  x -= box.length * std::floor(x / box.length);
  if (x >= box.length) x = 0.0;
  return crossed;
}

}  // namespace shearcell
