#pragma once
// Exact orientation and in-circle predicates for the Delaunay triangulation.
//
// Each predicate first evaluates its determinant in plain floating point and accepts the sign when
// the result exceeds an a-priori error bound (Shewchuk's stage-A bounds, "Adaptive Precision
// Floating-Point Arithmetic and Fast Robust Geometric Predicates", 1997). Otherwise it recomputes
// the determinant exactly as a floating-point expansion (sums of non-overlapping doubles built with
// two-sum and Dekker's split two-product). The sign is then exact for every input for which no
// intermediate product overflows or underflows (coordinate differences between about 1e-140 and
// 1e140), the same domain as Shewchuk's predicates.
//
// Only the filters are inline. They stay valid under floating-point contraction: fusing a product
// into an addition removes one rounding, and the bounds hold for every pattern of roundings no
// larger than one unit roundoff, including "no rounding". The exact stage does not survive
// contraction (Dekker's split and two-product need every product rounded on its own), so it lives
// in predicates.cpp, which is compiled with -ffp-contract=off -fno-fast-math (kernels/*.cpp).
// Nothing here may be compiled with -ffast-math, which would reassociate the filters.
//
// Periodic images whose translated coordinates are not representable (x + offset rounds) are
// handled by the `SumPoint` variants: the exact coordinates are sums of a few doubles, the filter
// runs on the rounded coordinates with a bound widened by their rounding error, and the exact stage
// works on the sums themselves.
#include <algorithm>
#include <array>
#include <cmath>

namespace shearcell {

struct Point2 {
  double x;
  double y;
};

namespace predicates {

inline constexpr double kUnitRoundoff = 0x1p-53;
/// Shewchuk's stage-A bounds (ccwerrboundA, iccerrboundA), relative to the permanents below.
inline constexpr double kOrientErrorBound = (3.0 + 16.0 * kUnitRoundoff) * kUnitRoundoff;
inline constexpr double kIncircleErrorBound = (10.0 + 96.0 * kUnitRoundoff) * kUnitRoundoff;
/// Relative slack on the widened bounds, for the rounding of the bounds' own arithmetic.
inline constexpr double kBoundSlack = 1.0 + 0x1p-40;

/// The exact stages: the determinant as an expansion, returned as its largest component (exact
/// sign, magnitude within about an ulp).
double orient2d_exact(Point2 a, Point2 b, Point2 c);
double incircle_exact(Point2 a, Point2 b, Point2 c, Point2 d);

/// The plain floating-point determinants, evaluated exactly as the filters below assume.
inline double orient2d_determinant(Point2 a, Point2 b, Point2 c) {
  return (a.x - c.x) * (b.y - c.y) - (a.y - c.y) * (b.x - c.x);
}
inline double incircle_determinant(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double adx = a.x - d.x, ady = a.y - d.y;
  const double bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  return alift * (bdx * cdy - cdx * bdy) + blift * (cdx * ady - adx * cdy) +
         clift * (adx * bdy - bdx * ady);
}

/// Static filter: for points whose coordinate differences are all at most `extent` in magnitude
/// (e.g. the larger side of their bounding box) and whose coordinates are each within
/// `coordinate_error` of the exact ones, a plain determinant larger in magnitude than the bound has
/// the exact sign. One comparison instead of the dynamic filter's permanent, for the price of a
/// bound that is loose for small triangles (the dynamic filter then decides).
struct StaticBounds {
  double orient;
  double incircle;
  double circle;  ///< for `CircleCoefficients::test`
};
StaticBounds static_bounds(double extent, double coordinate_error);

/// The in-circle test of one triangle, prepared once so that each query costs ~10 flops and no
/// division. Relative to the apex a, with B = b - a and C = c - a (a, b, c counter-clockwise) and
/// P = p - a for the query p:
///
///   incircle(a, b, c, p) = P_x G + P_y F - |P|^2 D,
///   D = B_x C_y - B_y C_x,  G = C_y |B|^2 - B_y |C|^2,  F = B_x |C|^2 - C_x |B|^2,
///
/// the cofactor expansion of the 3x3 in-circle determinant of the rows (B, |B|^2), (C, |C|^2),
/// (P, |P|^2) along its last row, with the sign that makes "p inside" positive. (G, F) is 2 D times
/// the circumcenter minus a, so the value is D (R^2 - |p - center|^2).
///
/// Error bound. Every input is a double, so each difference is one rounding of an exact value.
/// Write each floating-point operation as exact(1 + delta), |delta| <= u = 2^-53. Expanding the
/// evaluation tree below into monomials of the exact differences (px cy bx bx, ...), each monomial
/// collects one factor (1 + delta) per rounding on its path to the result: a difference 1, a
/// square 3 (two differences and the product), a lift 4, D 4, G and F 7 (a difference, a lift,
/// the product, the subtraction), px G and py F 9, their sum 10, |P|^2 D 9, the final subtraction
/// 11. So the computed value is sum_i t_i (1 + theta_i), |theta_i| <= gamma_11 = 11u / (1 - 11u)
/// < (11 + 122u) u, and it is off the exact value by at most gamma_11 sum_i |t_i| (Higham, Accuracy
/// and Stability of Numerical Algorithms, 2002, section 3.1). The same expansion with absolute
/// values is
///   sum_i |t_i| = |P_x| (|C_y| |B|^2 + |B_y| |C|^2) + |P_y| (|B_x| |C|^2 + |C_x| |B|^2)
///               + |P|^2 (|B_x C_y| + |B_y C_x|),
/// at most 4 m^4 + 4 m^4 + 4 m^4 = 12 m^4 when every exact coordinate difference (the query's
/// included) is at most m. Contraction into fused multiply-adds (which the build disables, see the
/// CMake ISO mode, but which the bound survives) only removes roundings. Underflow adds an absolute
/// error |eta| <= 2^-1075 per product instead of the relative one; carried through the later
/// products (by factors of at most 2 m^2, 2 m, or 1) these total at most (16 m^2 + 4 m + 3) 2^-1075
/// < 2^-1070 max(1, m^2) (and also cover the underflow of the bound's own arithmetic). The
/// coordinate-error term (for rounded periodic images) is that of `incircle_sign_filtered`, which
/// bounds the change of the exact polynomial, whichever way it is evaluated. `static_bounds` sums
/// the three; a computed value beyond it has the exact sign of incircle(a, b, c, p).
struct CircleCoefficients {
  double d, g, f;

  /// Prepares the test of triangle (apex, apex + b, apex + c), given the differences to the apex
  /// and their lifts |b|^2, |c|^2, each computed as `difference` and `lift` do.
  static CircleCoefficients make(double bx, double by, double blift, double cx, double cy,
                                 double clift) {
    return {bx * cy - by * cx, cy * blift - by * clift, bx * clift - cx * blift};
  }
  static double lift(double x, double y) { return x * x + y * y; }

  /// incircle(apex, b, c, p) in floating point; its sign is exact when beyond the bound.
  double test(Point2 apex, Point2 p) const {
    const double px = p.x - apex.x, py = p.y - apex.y;
    return (px * g + py * f) - lift(px, py) * d;
  }
};

/// Twice the signed area of triangle (a, b, c): positive when a, b, c turn counter-clockwise,
/// negative when clockwise, zero when collinear. The sign is exact; the magnitude approximate.
inline double orient2d(Point2 a, Point2 b, Point2 c) {
  const double left = (a.x - c.x) * (b.y - c.y);
  const double right = (a.y - c.y) * (b.x - c.x);
  const double determinant = left - right;
  const double bound = kOrientErrorBound * (std::abs(left) + std::abs(right));
  if (determinant > bound || -determinant > bound) return determinant;
  return orient2d_exact(a, b, c);
}

/// Positive when d lies inside the circle through a, b, c (taken counter-clockwise), negative when
/// outside, zero when the four points are cocircular. The sign is exact; the magnitude approximate.
/// If a, b, c are clockwise the sign is reversed.
inline double incircle(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double adx = a.x - d.x, ady = a.y - d.y;
  const double bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double determinant =
      alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * alift +
                           (std::abs(cdxady) + std::abs(adxcdy)) * blift +
                           (std::abs(adxbdy) + std::abs(bdxady)) * clift;
  const double bound = kIncircleErrorBound * permanent;
  if (determinant > bound || -determinant > bound) return determinant;
  return incircle_exact(a, b, c, d);
}

/// A point whose exact coordinates are x = sum(x), y = sum(y), the sums taken without rounding.
struct SumPoint {
  std::array<double, 5> x;
  std::array<double, 5> y;
};

/// The exact coordinates of p + i u + j w, for lattice vectors u and w (products split exactly).
SumPoint translated_point(Point2 p, int i, int j, Point2 u, Point2 w);

/// An upper bound on the distance, per coordinate, between the exact point and `rounded`.
double rounding_error_bound(const SumPoint& exact, Point2 rounded);

/// Exact sign (+1, -1, 0) of orient2d on the exact coordinates.
int orient2d_sign(const SumPoint& a, const SumPoint& b, const SumPoint& c);

/// Exact sign (+1, -1, 0) of incircle on the exact coordinates.
int incircle_sign(const SumPoint& a, const SumPoint& b, const SumPoint& c, const SumPoint& d);

/// The sign of orient2d for points known only to within `coordinate_error` per coordinate of the
/// given ones: +1 or -1 when that sign holds for every such point, 0 when the filter cannot decide
/// (the caller then evaluates the exact `SumPoint` form).
///
/// Widening: each exact coordinate difference is within delta = 2 coordinate_error of the one
/// formed from the given points, and every difference is at most m in magnitude, so orient2d moves
/// by at most q = 4 delta m + 2 delta^2. In incircle, each lift and each cross product moves by at
/// most q and is at most 2 m^2, so each of the three lift * cross terms moves by 4 m^2 q + q^2.
inline int orient2d_sign_filtered(Point2 a, Point2 b, Point2 c, double coordinate_error) {
  const double acx = a.x - c.x, acy = a.y - c.y;
  const double bcx = b.x - c.x, bcy = b.y - c.y;
  const double left = acx * bcy;
  const double right = acy * bcx;
  const double determinant = left - right;
  const double delta = 2.0 * coordinate_error;
  const double m =
      std::max(std::max(std::abs(acx), std::abs(acy)), std::max(std::abs(bcx), std::abs(bcy)));
  const double coordinate_term = 4.0 * delta * m + 2.0 * delta * delta;
  const double bound =
      (kOrientErrorBound * (std::abs(left) + std::abs(right)) + coordinate_term) * kBoundSlack;
  if (determinant > bound) return 1;
  if (-determinant > bound) return -1;
  return 0;
}

/// As `orient2d_sign_filtered`, for incircle.
inline int incircle_sign_filtered(Point2 a, Point2 b, Point2 c, Point2 d, double coordinate_error) {
  const double adx = a.x - d.x, ady = a.y - d.y;
  const double bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double determinant =
      alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * alift +
                           (std::abs(cdxady) + std::abs(adxcdy)) * blift +
                           (std::abs(adxbdy) + std::abs(bdxady)) * clift;
  const double delta = 2.0 * coordinate_error;
  const double m = std::max(
      std::max(std::max(std::abs(adx), std::abs(ady)), std::max(std::abs(bdx), std::abs(bdy))),
      std::max(std::abs(cdx), std::abs(cdy)));
  const double q = 4.0 * delta * m + 2.0 * delta * delta;
  const double coordinate_term = 12.0 * m * m * q + 3.0 * q * q;
  const double bound = (kIncircleErrorBound * permanent + coordinate_term) * kBoundSlack;
  if (determinant > bound) return 1;
  if (-determinant > bound) return -1;
  return 0;
}

}  // namespace predicates
}  // namespace shearcell
