#pragma once
// The one generic pair loop, templated on a tiny contact-law type (as HOOMD-blue's evaluators): the
// frictional and frictionless kernels, the double and mixed-precision kernels and the stress
// sampling variant are instantiations of this one body.
//
// Phase one of the two-phase force evaluation: every listed pair computes its own force (no write
// conflicts, so any split of [begin, end) over threads is race-free and the result is independent
// of the split), and the per-grain sums are formed in a fixed order (here, per force segment, and
// in integrate.h for the pairs between segments), which makes the trajectory bit-identical for any
// thread count. In the step the forces live only in a thread's small ring buffer (PairForceRing)
// until they are summed; storing them per pair is optional.
//
// Vectorisation. Pairs are processed in blocks of kPairBlock, each in four stages:
//   0. load both grains of every pair into block buffers: from the grain view (one record per
//      grain, 64 bytes frictional, 32 frictionless, read with one or two loads per grain and
//      transposed in registers: Zen's gathers cost more than twice as much) or, without a view,
//      with gathers from the grain arrays;
//   1. separations and contact tests (the shared code of lees_edwards.h);
//   2. square roots, with SIMD instructions: std::sqrt may set errno, and with errno semantics
//      (the build does not pass -fno-math-errno) GCC vectorises no loop that calls it; the
//      hardware root is correctly rounded, so the value is the one std::sqrt returns;
//   3. forces (the shared code of contact_law.h).
// Stages 1 and 3 are plain `omp simd` loops. Every block is padded to whole vectors, so every pair
// goes through the same vector code whatever block or thread it falls in: its force does not
// depend on the split.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "kernels/contact_law.h"
#include "kernels/lees_edwards.h"
#include "kernels/range_split.h"

namespace shearcell {

struct PairForceInput {
  const double* __restrict x;
  const double* __restrict y;
  const double* __restrict vx;
  const double* __restrict vy;
  const double* __restrict omega;  ///< unused by frictionless laws
  const double* __restrict radius;
  const std::int32_t* __restrict pair_i;
  const std::int32_t* __restrict pair_j;
  const double* __restrict damping;  ///< eta_n per pair
  /// Optional: the grain view (see GrainView); when given, the pair loop reads the grains' x, y,
  /// vx, vy (and omega, radius: frictional laws) from it instead of from the arrays above.
  const double* __restrict view = nullptr;
  /// Per pair, R_i + R_j: frictionless laws take the contact distance from here (they read no
  /// radius), frictional laws from the radii, which their rolling velocity needs anyway.
  const double* __restrict contact_distance = nullptr;
};

/// The grain view: per grain, the values the pair loop reads, in one record of `stride` doubles:
/// x, y and the velocity estimate (vx, vy), then for frictional laws omega, the radius and two
/// unused slots (64 bytes); a frictionless record is those first four alone (32 bytes: half the
/// loads, a third of the shuffles, half the cache). The grain pass writes it as it moves the
/// grains (integrate.h).
struct GrainView {
  static constexpr std::size_t stride(bool friction) { return friction ? 8 : 4; }
  enum Field { kX = 0, kY, kVx, kVy, kOmega, kRadius };
};

struct PairForceOutput {
  /// Per pair: force on j (its opposite acts on i). compute_pair_forces requires them;
  /// compute_segment_forces writes them only when not null (tests and diagnostics read them; the
  /// step does not, and skipping these streams saves 24 bytes of writes per pair).
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict ft;      ///< tangential force on j along t (frictional laws only)
  double* __restrict spring;  ///< tangential spring xi, updated in place (frictional laws only)
};

/// Contact sums of one sampled step: the contact part of sum f (x) l, with f the force on i from j
/// and l = r_i - r_j (compression positive), and the number of touching pairs (overlap > 0).
struct PairSums {
  double virial_xx = 0, virial_xy = 0, virial_yx = 0, virial_yy = 0;
  std::int64_t contacts = 0;
  PairSums& operator+=(const PairSums& o) {
    virial_xx += o.virial_xx;
    virial_xy += o.virial_xy;
    virial_yx += o.virial_yx;
    virial_yy += o.virial_yy;
    contacts += o.contacts;
    return *this;
  }
};

namespace detail {

/// Pairs per block: the stage buffers (about 20 kB) stay in L1 between the stages.
inline constexpr std::size_t kPairBlock = 128;
/// Every block is padded to a multiple of this many entries, at least the widest vector of any
/// stage, so that every entry goes through the vector body of every loop. A remainder loop would
/// contract multiply-adds differently (scalar code against vector code), and an entry's force
/// would then depend on where the block boundaries fall, i.e. on the thread count.
inline constexpr std::size_t kPairLanes = 32;

/// v[k] = sqrt(v[k]) for k < n, n a multiple of 16 and v 64-byte aligned.
inline void sqrt_block(double* __restrict v, std::size_t n) {
#if defined(__AVX512F__)
  for (std::size_t k = 0; k < n; k += 8)
    _mm512_store_pd(v + k, _mm512_maskz_sqrt_pd(0xFF, _mm512_load_pd(v + k)));
#elif defined(__AVX__)
  for (std::size_t k = 0; k < n; k += 4)
    _mm256_store_pd(v + k, _mm256_sqrt_pd(_mm256_load_pd(v + k)));
#elif defined(__SSE2__)
  for (std::size_t k = 0; k < n; k += 2) _mm_store_pd(v + k, _mm_sqrt_pd(_mm_load_pd(v + k)));
#else
  for (std::size_t k = 0; k < n; ++k) v[k] = std::sqrt(v[k]);
#endif
}

inline void sqrt_block(float* __restrict v, std::size_t n) {
#if defined(__AVX512F__)
  for (std::size_t k = 0; k < n; k += 16)
    _mm512_store_ps(v + k, _mm512_maskz_sqrt_ps(0xFFFF, _mm512_load_ps(v + k)));
#elif defined(__AVX__)
  for (std::size_t k = 0; k < n; k += 8)
    _mm256_store_ps(v + k, _mm256_sqrt_ps(_mm256_load_ps(v + k)));
#elif defined(__SSE2__)
  for (std::size_t k = 0; k < n; k += 4) _mm_store_ps(v + k, _mm_sqrt_ps(_mm_load_ps(v + k)));
#else
  for (std::size_t k = 0; k < n; ++k) v[k] = std::sqrt(v[k]);
#endif
}

#if defined(__AVX512F__)
// GCC 12's unmasked forms of these intrinsics pass _mm512_undefined_pd(), which trips
// -Wmaybe-uninitialized; the all-ones masked forms are the same instructions.
inline __m512d unpack_low(__m512d a, __m512d b) {
  return _mm512_maskz_unpacklo_pd(0xFF, a, b);
}
inline __m512d unpack_high(__m512d a, __m512d b) {
  return _mm512_maskz_unpackhi_pd(0xFF, a, b);
}
/// (low | high), and the halves of a.
inline __m512d join_halves(__m256d low, __m256d high) {
  const __m512d zero = _mm512_setzero_pd();
  return _mm512_maskz_insertf64x4(0xFF, _mm512_maskz_insertf64x4(0xFF, zero, low, 0), high, 1);
}
inline __m256d lower_half(__m512d a) {
  return _mm512_maskz_extractf64x4_pd(0xFF, a, 0);
}
inline __m256d upper_half(__m512d a) {
  return _mm512_maskz_extractf64x4_pd(0xFF, a, 1);
}
/// 128-bit lanes (a[0], a[2], b[0], b[2]) for kOdd = 0, (a[1], a[3], b[1], b[3]) for kOdd = 1.
template <int kOdd>
inline __m512d pick_lanes(__m512d a, __m512d b) {
  return _mm512_maskz_shuffle_f64x2(0xFF, a, b, kOdd ? 0xdd : 0x88);
}

/// out[f] lane l = in[l] lane f, for 8 x 8 doubles.
inline void transpose8(const __m512d in[8], __m512d out[8]) {
  const __m512d t0 = unpack_low(in[0], in[1]), t1 = unpack_high(in[0], in[1]);
  const __m512d t2 = unpack_low(in[2], in[3]), t3 = unpack_high(in[2], in[3]);
  const __m512d t4 = unpack_low(in[4], in[5]), t5 = unpack_high(in[4], in[5]);
  const __m512d t6 = unpack_low(in[6], in[7]), t7 = unpack_high(in[6], in[7]);
  const __m512d u0 = pick_lanes<0>(t0, t2), u1 = pick_lanes<1>(t0, t2);
  const __m512d u2 = pick_lanes<0>(t1, t3), u3 = pick_lanes<1>(t1, t3);
  const __m512d u4 = pick_lanes<0>(t4, t6), u5 = pick_lanes<1>(t4, t6);
  const __m512d u6 = pick_lanes<0>(t5, t7), u7 = pick_lanes<1>(t5, t7);
  out[0] = pick_lanes<0>(u0, u4);
  out[4] = pick_lanes<1>(u0, u4);
  out[2] = pick_lanes<0>(u1, u5);
  out[6] = pick_lanes<1>(u1, u5);
  out[1] = pick_lanes<0>(u2, u6);
  out[5] = pick_lanes<1>(u2, u6);
  out[3] = pick_lanes<0>(u3, u7);
  out[7] = pick_lanes<1>(u3, u7);
}
#endif

/// The fields of grain idx[k], k < n (a multiple of 8), from the view to field[f][k]: all six of
/// a frictional record, or the four of a frictionless one.
template <bool kFriction>
inline void load_view(const double* __restrict view, const std::int32_t* __restrict idx,
                      std::size_t n, double* const* field) {
  constexpr std::size_t kStride = GrainView::stride(kFriction);
  constexpr int kFields = kFriction ? 6 : 4;
#if defined(__AVX512F__)
  if constexpr (kFriction) {
    for (std::size_t k = 0; k < n; k += 8) {
      __m512d rows[8], columns[8];
      for (int l = 0; l < 8; ++l) rows[l] = _mm512_load_pd(view + kStride * idx[k + l]);
      transpose8(rows, columns);
      for (int f = 0; f < kFields; ++f) _mm512_store_pd(field[f] + k, columns[f]);
    }
  } else {
    // Records of 4 doubles, two per register, paired as (grain 0 | 2), (1 | 3), (4 | 6), (5 | 7)
    // of the 8, so that the unpacks and lane picks below leave each field in grain order.
    auto pair_rows = [&](std::size_t k, int a, int b) {
      return join_halves(_mm256_load_pd(view + kStride * idx[k + a]),
                         _mm256_load_pd(view + kStride * idx[k + b]));
    };
    for (std::size_t k = 0; k < n; k += 8) {
      const __m512d p0 = pair_rows(k, 0, 2), p1 = pair_rows(k, 1, 3);
      const __m512d p2 = pair_rows(k, 4, 6), p3 = pair_rows(k, 5, 7);
      // (x, x, vx, vx) of grains 0 1 | 2 3, and 4 5 | 6 7; (y, y, vy, vy) likewise.
      const __m512d xv_low = unpack_low(p0, p1), yv_low = unpack_high(p0, p1);
      const __m512d xv_high = unpack_low(p2, p3), yv_high = unpack_high(p2, p3);
      _mm512_store_pd(field[GrainView::kX] + k, pick_lanes<0>(xv_low, xv_high));
      _mm512_store_pd(field[GrainView::kVx] + k, pick_lanes<1>(xv_low, xv_high));
      _mm512_store_pd(field[GrainView::kY] + k, pick_lanes<0>(yv_low, yv_high));
      _mm512_store_pd(field[GrainView::kVy] + k, pick_lanes<1>(yv_low, yv_high));
    }
  }
#else
  for (std::size_t k = 0; k < n; ++k)
    for (int f = 0; f < kFields; ++f) field[f][k] = view[kStride * idx[k] + f];
#endif
}

/// The fields both records share (x, y, vx, vy), of grain g, to its record r.
inline void store_motion(double* __restrict r, std::size_t g, const double* x, const double* y,
                         const double* vx, const double* vy) {
  r[GrainView::kX] = x[g];
  r[GrainView::kY] = y[g];
  r[GrainView::kVx] = vx[g];
  r[GrainView::kVy] = vy[g];
}

}  // namespace detail

/// Writes the frictional view records of grains [first, first + count) from the grain arrays.
inline void store_grain_view(double* __restrict view, std::size_t first, std::size_t count,
                             const double* x, const double* y, const double* vx, const double* vy,
                             const double* omega, const double* radius) {
  constexpr std::size_t kStride = GrainView::stride(true);
  std::size_t k = 0;
#if defined(__AVX512F__)
  const __m512d zero = _mm512_setzero_pd();
  for (; k + 8 <= count; k += 8) {
    const std::size_t g = first + k;
    const __m512d fields[8] = {_mm512_loadu_pd(x + g),
                               _mm512_loadu_pd(y + g),
                               _mm512_loadu_pd(vx + g),
                               _mm512_loadu_pd(vy + g),
                               _mm512_loadu_pd(omega + g),
                               _mm512_loadu_pd(radius + g),
                               zero,
                               zero};
    __m512d rows[8];
    detail::transpose8(fields, rows);
    for (int l = 0; l < 8; ++l) _mm512_store_pd(view + kStride * (g + l), rows[l]);
  }
#endif
  for (; k < count; ++k) {
    const std::size_t g = first + k;
    double* r = view + kStride * g;
    detail::store_motion(r, g, x, y, vx, vy);
    r[GrainView::kOmega] = omega[g];
    r[GrainView::kRadius] = radius[g];
    r[6] = r[7] = 0.0;
  }
}

/// Writes the frictionless view records (x, y, vx, vy) of grains [first, first + count).
inline void store_grain_view(double* __restrict view, std::size_t first, std::size_t count,
                             const double* x, const double* y, const double* vx, const double* vy) {
  constexpr std::size_t kStride = GrainView::stride(false);
  std::size_t k = 0;
#if defined(__AVX512F__)
  // The inverse of load_view's shuffles: (x, y) and (vx, vy) pairs per grain, then each register
  // holds records (g | g + 2) for its two 256-bit stores.
  const __m512i even_rows = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);
  const __m512i odd_rows = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
  for (; k + 8 <= count; k += 8) {
    const std::size_t g = first + k;
    const __m512d fx = _mm512_loadu_pd(x + g), fy = _mm512_loadu_pd(y + g);
    const __m512d fvx = _mm512_loadu_pd(vx + g), fvy = _mm512_loadu_pd(vy + g);
    // (x, y) of grains 0 2 4 6 and 1 3 5 7; (vx, vy) likewise.
    const __m512d xy_even = detail::unpack_low(fx, fy), xy_odd = detail::unpack_high(fx, fy);
    const __m512d v_even = detail::unpack_low(fvx, fvy), v_odd = detail::unpack_high(fvx, fvy);
    const __m512d rows[4] = {_mm512_permutex2var_pd(xy_even, even_rows, v_even),  // grains 0 | 2
                             _mm512_permutex2var_pd(xy_odd, even_rows, v_odd),    // 1 | 3
                             _mm512_permutex2var_pd(xy_even, odd_rows, v_even),   // 4 | 6
                             _mm512_permutex2var_pd(xy_odd, odd_rows, v_odd)};    // 5 | 7
    constexpr int kFirst[4] = {0, 1, 4, 5};
    for (int m = 0; m < 4; ++m) {
      double* r = view + kStride * (g + kFirst[m]);
      _mm256_store_pd(r, detail::lower_half(rows[m]));
      _mm256_store_pd(r + 2 * kStride, detail::upper_half(rows[m]));
    }
  }
#endif
  for (; k < count; ++k) {
    const std::size_t g = first + k;
    detail::store_motion(view + kStride * g, g, x, y, vx, vy);
  }
}

namespace detail {

/// The per-call constants of the pair loop, in its arithmetic precision.
template <class Real>
struct PairConstants {
  Real kn, kt, mu, dt;
  explicit PairConstants(const ContactParameters& law, double step)
      : kn(Real(law.normal_stiffness)),
        kt(Real(law.tangential_stiffness)),
        mu(Real(law.friction)),
        dt(Real(step)) {}
};

struct PairAccumulator {
  double vxx = 0, vxy = 0, vyx = 0, vyy = 0;
  std::int64_t contacts = 0;
};

/// The pair loop over `padded` entries, a multiple of kPairLanes and at most kPairBlock: entry k
/// joins grains li[k] and lj[k] with damping eta[k], contact distance reach_in[k] (frictionless
/// laws; frictional ones add the radii) and tangential spring xi_inout[k] (frictional laws;
/// updated in place), and its force on lj[k] goes to fx_out[k], fy_out[k], ft_out[k]. An entry
/// with li[k] == lj[k] is a placeholder (for a pair evaluated elsewhere, or padding; its contact
/// distance must be positive): it is treated as not touching, yields exact zeros and reads no
/// grain but lj[k].
template <class Law, class Real, bool kSample>
inline void pair_lanes(const LeesEdwardsBox& b, const PairConstants<Real>& c,
                       const PairForceInput& in, std::size_t padded,
                       const std::int32_t* __restrict li, const std::int32_t* __restrict lj,
                       const double* __restrict eta, const double* __restrict reach_in,
                       double* __restrict xi_inout, double* __restrict fx_out,
                       double* __restrict fy_out, double* __restrict ft_out, PairAccumulator& acc) {
  const Real kn = c.kn, kt = c.kt, mu = c.mu, dt = c.dt;

  // Stage 0: both grains of every entry, field by field (x, y, vx, vy, and for frictional laws
  // omega and the radius).
  constexpr int kFields = Law::kFriction ? 6 : 4;
  alignas(64) double gi[kFields][kPairBlock], gj[kFields][kPairBlock];
  {
    double* fi[kFields];
    double* fj[kFields];
    for (int f = 0; f < kFields; ++f) {
      fi[f] = gi[f];
      fj[f] = gj[f];
    }
    if (in.view != nullptr) {
      load_view<Law::kFriction>(in.view, li, padded, fi);
      load_view<Law::kFriction>(in.view, lj, padded, fj);
    } else {
      const double* const arrays[6] = {in.x, in.y, in.vx, in.vy, in.omega, in.radius};
      for (int f = 0; f < kFields; ++f) {
        const double* __restrict a = arrays[f];
        double* __restrict ti = fi[f];
        double* __restrict tj = fj[f];
#pragma omp simd
        for (std::size_t k = 0; k < padded; ++k) {
          ti[k] = a[li[k]];
          tj[k] = a[lj[k]];
        }
      }
    }
  }
  const double* __restrict xi = gi[GrainView::kX];
  const double* __restrict yi = gi[GrainView::kY];
  const double* __restrict vxi = gi[GrainView::kVx];
  const double* __restrict vyi = gi[GrainView::kVy];
  const double* __restrict xj = gj[GrainView::kX];
  const double* __restrict yj = gj[GrainView::kY];
  const double* __restrict vxj = gj[GrainView::kVx];
  const double* __restrict vyj = gj[GrainView::kVy];
  // Frictional laws only (a frictionless block has no such rows: these then point at x, unread).
  const double* __restrict wi = gi[Law::kFriction ? GrainView::kOmega : 0];
  const double* __restrict ri_b = gi[Law::kFriction ? GrainView::kRadius : 0];
  const double* __restrict wj = gj[Law::kFriction ? GrainView::kOmega : 0];
  const double* __restrict rj_b = gj[Law::kFriction ? GrainView::kRadius : 0];

  // Stage buffers: separation (double, as it was formed), image index, |r| or the contact distance
  // (Real) whose root the middle stage takes, and the contact test as a factor 1 or 0.
  alignas(64) double sep_x[kPairBlock], sep_y[kPairBlock];
  alignas(64) std::int32_t image[kPairBlock];
  alignas(64) Real root[kPairBlock], touch[kPairBlock], reach[kPairBlock];

  // Stage 1: separations.
#pragma omp simd
  for (std::size_t k = 0; k < padded; ++k) {
    const PairSeparation s = separation(b, xi[k], yi[k], xj[k], yj[k]);
    sep_x[k] = s.dx;
    sep_y[k] = s.dy;
    image[k] = s.image;
    const Real dx = Real(s.dx), dy = Real(s.dy);
    const Real contact_distance = Real(Law::kFriction ? ri_b[k] + rj_b[k] : reach_in[k]);
    const Real r2 = dx * dx + dy * dy;
    // Far pairs evaluate at a safe distance and are masked out, so the loops have no branch. The
    // mask enters the force stage as a factor: a multiplication gives GCC no repeated condition
    // to thread into branches, which would keep it from vectorising that loop.
    const bool touching = (r2 < contact_distance * contact_distance) & (li[k] != lj[k]);
    root[k] = touching ? r2 : contact_distance * contact_distance;
    touch[k] = touching ? Real(1) : Real(0);
    reach[k] = contact_distance;
  }

  // Stage 2: the roots.
  sqrt_block(root, padded);

  // Stage 3: forces.
  double vxx = acc.vxx, vxy = acc.vxy, vyx = acc.vyx, vyy = acc.vyy;
  std::int64_t contacts = acc.contacts;
#pragma omp simd reduction(+ : vxx, vxy, vyx, vyy, contacts)
  for (std::size_t k = 0; k < padded; ++k) {
    double dvx_d, dvy_d;
    relative_velocity(b, image[k], vxi[k], vyi[k], vxj[k], vyj[k], dvx_d, dvy_d);
    const Real dx = Real(sep_x[k]), dy = Real(sep_y[k]), dvx = Real(dvx_d), dvy = Real(dvy_d);
    const Real contact_distance = reach[k];
    const Real on = touch[k];
    const Real r = root[k];
    const Real inv_r = Real(1) / r;
    const Real nx = dx * inv_r, ny = dy * inv_r;
    // Far pairs took the root of contact_distance^2, which is exactly contact_distance (a
    // correctly rounded sqrt(x * x) is |x| in binary floating point): their overlap is 0.
    const Real overlap = contact_distance - r;
    const Real vn = dvx * nx + dvy * ny;
    const Real fn = normal_force(kn, Real(eta[k]), overlap, vn) * on;
    Real fx = fn * nx, fy = fn * ny;
    if constexpr (Law::kFriction) {
      const Real vt = tangential_velocity(dvx, dvy, nx, ny, Real(wi[k]), Real(ri_b[k]), Real(wj[k]),
                                          Real(rj_b[k]));
      Real xi = Real(xi_inout[k]);
      Real ft = tangential_force(kt, mu, fn, vt, dt, xi);
      // A pair that is not touching forgets its history: a new contact starts unloaded.
      xi *= on;
      ft *= on;
      xi_inout[k] = double(xi);
      ft_out[k] = double(ft);
      fx -= ft * ny;
      fy += ft * nx;
    }
    fx_out[k] = double(fx);
    fy_out[k] = double(fy);
    if constexpr (kSample) {
      // f on i from j is -F; l = r_i - r_j = -(dx, dy): f_a l_b = F_a d_b.
      vxx += double(fx) * sep_x[k];
      vxy += double(fx) * sep_y[k];
      vyx += double(fy) * sep_x[k];
      vyy += double(fy) * sep_y[k];
      contacts += static_cast<std::int64_t>(on);
    }
  }
  acc.vxx = vxx;
  acc.vxy = vxy;
  acc.vyx = vyx;
  acc.vyy = vyy;
  acc.contacts = contacts;
}

/// The pair loop over `count` <= kPairBlock entries, in place as pair_lanes; a block whose length
/// is not a multiple of kPairLanes goes through local buffers padded with placeholders.
template <class Law, class Real, bool kSample>
inline void pair_block(const LeesEdwardsBox& b, const PairConstants<Real>& c,
                       const PairForceInput& in, std::size_t count, const std::int32_t* bi,
                       const std::int32_t* bj, const double* eta, const double* reach, double* xi,
                       double* fx_out, double* fy_out, double* ft_out, PairAccumulator& acc) {
  if (count % kPairLanes == 0) {
    pair_lanes<Law, Real, kSample>(b, c, in, count, bi, bj, eta, reach, xi, fx_out, fy_out, ft_out,
                                   acc);
    return;
  }
  const std::size_t padded = (count + kPairLanes - 1) / kPairLanes * kPairLanes;
  alignas(64) std::int32_t li[kPairBlock], lj[kPairBlock];
  alignas(64) double leta[kPairBlock], lreach[kPairBlock], lxi[kPairBlock];
  alignas(64) double lfx[kPairBlock], lfy[kPairBlock], lft[kPairBlock];
  for (std::size_t k = 0; k < count; ++k) {
    li[k] = bi[k];
    lj[k] = bj[k];
    leta[k] = eta[k];
    lreach[k] = Law::kFriction ? 1.0 : reach[k];
    lxi[k] = Law::kFriction ? xi[k] : 0.0;
  }
  for (std::size_t k = count; k < padded; ++k) {
    li[k] = lj[k] = bj[0];
    leta[k] = lxi[k] = 0.0;
    lreach[k] = 1.0;  // any positive distance: a placeholder only needs a finite direction
  }
  pair_lanes<Law, Real, kSample>(b, c, in, padded, li, lj, leta, lreach, lxi, lfx, lfy, lft, acc);
  for (std::size_t k = 0; k < count; ++k) {
    fx_out[k] = lfx[k];
    fy_out[k] = lfy[k];
    if constexpr (Law::kFriction) {
      ft_out[k] = lft[k];
      xi[k] = lxi[k];
    }
  }
}

template <bool kSample>
PairSums to_sums(const PairAccumulator& acc) {
  PairSums sums;
  if constexpr (kSample) {
    sums.virial_xx = acc.vxx;
    sums.virial_xy = acc.vxy;
    sums.virial_yx = acc.vyx;
    sums.virial_yy = acc.vyy;
    sums.contacts = acc.contacts;
  }
  return sums;
}

/// Pairs [first, first + count) of the list (count <= kPairBlock) through pair_block.
template <class Law, class Real, bool kSample>
inline void pair_block_at(const LeesEdwardsBox& b, const PairConstants<Real>& c,
                          const PairForceInput& in, const PairForceOutput& out, std::size_t first,
                          std::size_t count, PairAccumulator& acc) {
  // Frictionless laws have no tangential arrays, frictional ones no contact distances (null
  // pointers, not to be offset).
  pair_block<Law, Real, kSample>(b, c, in, count, in.pair_i + first, in.pair_j + first,
                                 in.damping + first,
                                 Law::kFriction ? nullptr : in.contact_distance + first,
                                 Law::kFriction ? out.spring + first : nullptr, out.fx + first,
                                 out.fy + first, Law::kFriction ? out.ft + first : nullptr, acc);
}

}  // namespace detail

/// Forces of pairs [begin, end) in list order. Real is the arithmetic precision after the
/// separation (which is always formed in double from double positions); kSample adds the stress
/// sums.
template <class Law, class Real, bool kSample>
PairSums compute_pair_forces(const LeesEdwardsBox& box, const ContactParameters& law, double dt,
                             const PairForceInput& in, const PairForceOutput& out,
                             std::size_t begin, std::size_t end) {
  const LeesEdwardsBox b = box;  // a local copy: no store in the loops can alias it
  const detail::PairConstants<Real> c(law, dt);
  detail::PairAccumulator acc;
  for (std::size_t first = begin; first < end; first += detail::kPairBlock) {
    const std::size_t count = std::min(end - first, detail::kPairBlock);
    detail::pair_block_at<Law, Real, kSample>(b, c, in, out, first, count, acc);
  }
  return detail::to_sums<kSample>(acc);
}

/// Grains per force segment. The grain pass needs each grain's total pair force; summing it there
/// from the per-pair arrays costs three scattered reads per column pair (a grain's pairs as j lie
/// in rows up to thousands of slots back, out of L2). So the pair pass also sums per grain, while
/// the forces it just wrote are in L1: the terms of each pair whose two grains lie in the same
/// segment of kForceSegment slots. Segments are fixed by slot, independent of the thread count,
/// and the pair pass splits its work between threads at segment boundaries, so each segment's
/// sums have one writer and one order. The other pairs (about 11 % at 256: Hilbert blocks this
/// size have a short perimeter) stay with the grain pass (NeighborList::far_*). The size weighs
/// two costs: a smaller segment leaves more pairs far, a larger one's sums and term records no
/// longer fit in L1 beside the pair blocks. `FullStep/Frictional/Double` (bench_kernels) guards
/// it, against 128 and 512.
inline constexpr std::size_t kForceSegment = 256;

/// Whether pair (i, j) joins grains of different force segments: its j term is then summed by the
/// grain pass (a "far" pair), not by sum_segment.
inline bool crosses_segments(std::int32_t i, std::int32_t j) {
  return static_cast<std::size_t>(i) / kForceSegment != static_cast<std::size_t>(j) / kForceSegment;
}

/// Force segments of `grain_count` grains (the last one may be short).
inline std::size_t force_segment_count(std::size_t grain_count) {
  return (grain_count + kForceSegment - 1) / kForceSegment;
}

/// Doubles per far-force record: (F_x, F_y, F_t, unused) for frictional laws, (F_x, F_y) for
/// frictionless ones, so that a record is one aligned vector store.
template <bool kFriction>
inline constexpr std::size_t kFarRecord = kFriction ? 4 : 2;

/// What the segment sums write, and where each term goes. Per grain, the sums of its terms of the
/// pairs within its segment: force (x, y) and the tangential force sum (frictional only; torque =
/// -R sum F_t). And the force of every pair leaving the segment (a "far" pair), as one record
/// each in pair order: records [far_start[s], far_start[s + 1]) hold segment s's far pairs.
/// `pair_slot[p]` is where pair p's j term goes among its segment's term records (sum_segment):
/// j's place in the segment, or kForceSegment + r for the segment's r-th far pair. The list fixes
/// it (NeighborList::index_far), so the sums compute no index and test no condition.
struct SegmentSums {
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict ft;  ///< frictional only
  double* __restrict far_force;
  const std::int64_t* __restrict far_start;
  const std::int32_t* __restrict pair_slot;
};

/// Where sum_segment reads pair p's force: at p - base of the three arrays. A segment's place in a
/// thread's ring buffer (PairForceRing) in the step; the per-pair arrays themselves with base 0.
struct PairForceSource {
  const double* __restrict fx;
  const double* __restrict fy;
  const double* __restrict ft;  ///< frictional only
  std::int64_t base = 0;
};

/// A thread's window of pair forces: three arrays of 2 x `size` doubles (`size` a multiple of the
/// pair block, from pair_ring_size), 64-byte aligned. Blocks of the pair loop write their forces
/// at their place modulo `size`, and each force segment is summed from here as soon as its last
/// pair is done, while the forces are still in L1: the step never writes them to memory. Beside
/// it, the thread's term records for sum_segment (segment_term_records of them).
struct PairForceRing {
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict ft;  ///< frictional only (may be null otherwise)
  std::size_t size = 0;
  double* __restrict terms;
};

/// The ring size compute_segment_forces needs for this list: the pairs of the largest segment plus
/// a block, in whole blocks (a segment is summed when the block holding its last pair is done, and
/// then all of its pairs must still be in the ring). The ring's arrays hold twice this: a segment
/// that wraps around the end is summed from a copy of its head placed after the end, so that the
/// sums read it contiguously. As small as that allows, so that it stays in L1 beside the stage
/// buffers and the term records: a ring whose writes miss L1 pays the memory traffic it exists to
/// avoid. `FullStep/Frictional/Double/N:14641/threads:1` (bench_kernels) guards the size.
inline std::size_t pair_ring_size(const std::int64_t* row_start, std::size_t grain_count) {
  std::int64_t largest = 0;
  for (std::size_t first = 0; first < grain_count; first += kForceSegment) {
    const std::size_t last = std::min(grain_count, first + kForceSegment);
    largest = std::max(largest, row_start[last] - row_start[first]);
  }
  constexpr std::size_t kBlock = detail::kPairBlock;
  return (static_cast<std::size_t>(largest) + 2 * kBlock - 1) / kBlock * kBlock;
}

/// The term records sum_segment needs for this list (its `terms`, of kFarRecord doubles each): a
/// segment's grains and the most far pairs of any of its `segments` segments.
inline std::size_t segment_term_records(const std::int64_t* far_start, std::size_t segments) {
  std::int64_t most = 0;
  for (std::size_t s = 0; s < segments; ++s) most = std::max(most, far_start[s + 1] - far_start[s]);
  return kForceSegment + static_cast<std::size_t>(most);
}

namespace detail {
/// sum_segment's loop over the rows of grains [first, first + count): each pair's j term into
/// its record of `terms` (SegmentSums::pair_slot), each grain's sum (its j terms, then its row)
/// to `out`. One of three forms, by law and SIMD level; all add in the same order.
template <bool kFriction>
inline void sum_segment_rows(const std::int64_t* __restrict row_start, const PairForceSource& in,
                             std::size_t first, std::size_t count, const SegmentSums& out,
                             double* __restrict terms) {
  // Pair p's force is at p - in.base; the loops count q = p - in.base.
  const double* __restrict fx = in.fx;
  const double* __restrict fy = in.fy;
  const double* __restrict ft = in.ft;
  const std::int64_t shift = in.base;
  const std::int32_t* __restrict slots = out.pair_slot + shift;
  constexpr std::size_t kRecord = kFarRecord<kFriction>;
#if defined(__AVX__)
  if constexpr (kFriction) {
    const __m256d zero = _mm256_setzero_pd();
    const __m256d row_sign = _mm256_set_pd(0.0, 0.0, -0.0, -0.0);  // row terms: -F_x, -F_y, +F_t
    for (std::size_t k = 0; k < count; ++k) {
      __m256d sum = zero;
      const std::int64_t row_end = row_start[first + k + 1] - shift;
      for (std::int64_t q = row_start[first + k] - shift; q < row_end; ++q) {
        const __m256d f = _mm256_set_pd(0.0, ft[q], fy[q], fx[q]);  // lanes x, y, t, unused
        sum = _mm256_add_pd(sum, _mm256_xor_pd(f, row_sign));
        double* c = terms + 4 * static_cast<std::size_t>(slots[q]);
        _mm256_store_pd(c, _mm256_add_pd(_mm256_load_pd(c), f));
      }
      alignas(32) double v[4];
      _mm256_store_pd(v, _mm256_add_pd(_mm256_load_pd(terms + 4 * k), sum));
      out.fx[first + k] = v[0];
      out.fy[first + k] = v[1];
      out.ft[first + k] = v[2];
    }
    return;
  }
#endif
#if defined(__SSE2__)
  if constexpr (!kFriction) {
    const __m128d zero = _mm_setzero_pd();
    const __m128d row_sign = _mm_set1_pd(-0.0);  // row terms are -F
    for (std::size_t k = 0; k < count; ++k) {
      __m128d sum = zero;
      const std::int64_t row_end = row_start[first + k + 1] - shift;
      for (std::int64_t q = row_start[first + k] - shift; q < row_end; ++q) {
        const __m128d f = _mm_set_pd(fy[q], fx[q]);  // lanes x, y
        sum = _mm_add_pd(sum, _mm_xor_pd(f, row_sign));
        double* c = terms + 2 * static_cast<std::size_t>(slots[q]);
        _mm_store_pd(c, _mm_add_pd(_mm_load_pd(c), f));
      }
      const __m128d v = _mm_add_pd(_mm_load_pd(terms + 2 * k), sum);
      _mm_storel_pd(out.fx + first + k, v);
      _mm_storeh_pd(out.fy + first + k, v);
    }
    return;
  }
#endif
  for (std::size_t k = 0; k < count; ++k) {
    double sx = 0, sy = 0, st = 0;
    const std::int64_t row_end = row_start[first + k + 1] - shift;
    for (std::int64_t q = row_start[first + k] - shift; q < row_end; ++q) {
      const double px = fx[q], py = fy[q];
      sx -= px;
      sy -= py;
      double* c = terms + kRecord * static_cast<std::size_t>(slots[q]);
      c[0] += px;
      c[1] += py;
      if constexpr (kFriction) {
        const double pt = ft[q];
        st += pt;
        c[2] += pt;
      }
    }
    const double* c = terms + kRecord * k;
    out.fx[first + k] = c[0] + sx;
    out.fy[first + k] = c[1] + sy;
    if constexpr (kFriction) out.ft[first + k] = c[2] + st;
  }
}
}  // namespace detail

/// The near sums of the grains [first, last) of one segment (last - first <= kForceSegment), from
/// the pair forces of their rows: per grain, the sum of its terms as j (pairs in earlier rows of
/// the segment, ascending), plus the sum of its own row (ascending, from zero). A far pair's j
/// term goes to a record of its own, which becomes its far record, for the grain pass. `terms`
/// holds segment_term_records records, 64-byte aligned. The same function restores the sums and
/// records from stored pair forces (NeighborList::sum_stored_forces), which so come back bit for
/// bit.
///
/// With SIMD, a grain's (x, y[, t]) is one vector record: each update is one read-modify-write
/// instead of two or three, and each lane adds in the order of the scalar loop, so all three
/// forms give the same bits. A grain's j terms all come from earlier rows (j > i), so its sum is
/// complete when its own row is done. The far records start from -0, the identity of addition,
/// so each holds its pair's force to the bit (a force of -0 too). The loop is bound by its
/// instructions, not by memory: per pair it does three loads, one add for the row and one
/// read-modify-write for the j term, and a far pair takes the same path (its term record is its
/// far record, copied out once after the loop), with no second store and no select. Not inlined:
/// inside the pair pass's work loop the inner loop loses registers to the code around it (the
/// term base and output pointers reloaded from the stack at every pair).
/// `PairForces/Frictional/Double` and `FullStep/Frictional/Double` on one thread (bench_kernels)
/// guard both choices.
template <bool kFriction>
[[gnu::noinline]] void sum_segment(const std::int64_t* __restrict row_start,
                                   const PairForceSource& in, std::size_t first, std::size_t last,
                                   const SegmentSums& out, double* __restrict terms) {
  constexpr std::size_t kRecord = kFarRecord<kFriction>;
  const std::size_t count = last - first;
  const std::size_t s = first / kForceSegment;
  const std::int64_t far_first = out.far_start[s];
  const auto far_count = static_cast<std::size_t>(out.far_start[s + 1] - far_first);
  double* __restrict far_terms = terms + kRecord * kForceSegment;
  std::fill(terms, terms + kRecord * count, 0.0);
  for (std::size_t r = 0; r < far_count; ++r) {
    far_terms[kRecord * r] = far_terms[kRecord * r + 1] = -0.0;
    if constexpr (kFriction) {
      far_terms[kRecord * r + 2] = -0.0;
      far_terms[kRecord * r + 3] = 0.0;  // unused lane: the term adds 0 to it
    }
  }
  detail::sum_segment_rows<kFriction>(row_start, in, first, count, out, terms);
  std::copy(far_terms, far_terms + kRecord * far_count, out.far_force + kRecord * far_first);
}

/// Forces of the pairs of the grains in segments [segment_begin, segment_end) (rows in list
/// order), then the segments' near sums and far records, each segment as soon as its last pair is
/// done. Pairs are blocked as in compute_pair_forces, from the first pair of segment_begin, and
/// each block's forces go to the ring (`ring.size` >= pair_ring_size of this list), and to the
/// per-pair arrays of `out` too when those are given. A pair's force does not depend on the
/// blocks (padding), so neither does anything else.
template <class Law, class Real, bool kSample>
PairSums compute_segment_forces(const LeesEdwardsBox& box, const ContactParameters& law, double dt,
                                const PairForceInput& in, const PairForceOutput& out,
                                const std::int64_t* __restrict row_start, std::size_t grain_count,
                                std::size_t segment_begin, std::size_t segment_end,
                                const SegmentSums& sums, const PairForceRing& ring) {
  const LeesEdwardsBox b = box;
  const detail::PairConstants<Real> c(law, dt);
  detail::PairAccumulator acc;
  auto segment_first = [&](std::size_t s) { return std::min(s * kForceSegment, grain_count); };
  const auto begin = static_cast<std::size_t>(row_start[segment_first(segment_begin)]);
  const auto end = static_cast<std::size_t>(row_start[segment_first(segment_end)]);
  // Blocks start at multiples of kPairBlock from `begin`, and the ring's size is a multiple of
  // kPairBlock, so a block never wraps around the ring's end; a segment may.
  const bool store = out.fx != nullptr;
  std::size_t next = segment_begin;  // the first segment not yet summed
  auto sum_next = [&] {
    const std::size_t lo = segment_first(next), hi = segment_first(next + 1);
    const std::int64_t first_pair = row_start[lo];
    const std::size_t at =
        static_cast<std::size_t>(first_pair - static_cast<std::int64_t>(begin)) % ring.size;
    const std::size_t length = static_cast<std::size_t>(row_start[hi] - first_pair);
    if (at + length > ring.size) {
      // The segment runs on from the ring's end to its start: continue it past the end.
      const std::size_t head = at + length - ring.size;
      std::copy(ring.fx, ring.fx + head, ring.fx + ring.size);
      std::copy(ring.fy, ring.fy + head, ring.fy + ring.size);
      if constexpr (Law::kFriction) std::copy(ring.ft, ring.ft + head, ring.ft + ring.size);
    }
    const PairForceSource source{ring.fx + at, ring.fy + at,
                                 Law::kFriction ? ring.ft + at : nullptr, first_pair};
    sum_segment<Law::kFriction>(row_start, source, lo, hi, sums, ring.terms);
    ++next;
  };
  for (std::size_t first = begin; first < end; first += detail::kPairBlock) {
    const std::size_t count = std::min(end - first, detail::kPairBlock);
    const std::size_t at = (first - begin) % ring.size;
    double* __restrict rfx = ring.fx + at;
    double* __restrict rfy = ring.fy + at;
    double* __restrict rft = Law::kFriction ? ring.ft + at : nullptr;
    detail::pair_block<Law, Real, kSample>(
        b, c, in, count, in.pair_i + first, in.pair_j + first, in.damping + first,
        Law::kFriction ? nullptr : in.contact_distance + first,
        Law::kFriction ? out.spring + first : nullptr, rfx, rfy, rft, acc);
    if (store) {
      std::copy(rfx, rfx + count, out.fx + first);
      std::copy(rfy, rfy + count, out.fy + first);
      if constexpr (Law::kFriction) std::copy(rft, rft + count, out.ft + first);
    }
    const auto done = static_cast<std::int64_t>(first + count);
    while (next < segment_end && row_start[segment_first(next + 1)] <= done) sum_next();
  }
  // Segments without pairs (or a range with none) still need their sums (zeros).
  while (next < segment_end) sum_next();
  return detail::to_sums<kSample>(acc);
}

/// Thread t's share of the force segments of `grain_count` grains: [first, last), with the
/// boundaries placed so that each share holds about the same number of pairs.
inline std::pair<std::size_t, std::size_t> segment_share(const std::int64_t* row_start,
                                                         std::size_t grain_count, int t,
                                                         int threads) {
  const std::size_t segments = force_segment_count(grain_count);
  const std::int64_t pairs = row_start[grain_count];
  // The first segment whose first pair is at or past the share's target pair.
  auto boundary = [&](int k) -> std::size_t {
    if (k <= 0) return 0;
    if (k >= threads) return segments;
    const auto target =
        static_cast<std::int64_t>(split_point(static_cast<std::size_t>(pairs), k, threads));
    std::size_t lo = 0, hi = segments;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (row_start[mid * kForceSegment] < target)
        lo = mid + 1;
      else
        hi = mid;
    }
    return lo;
  };
  return {boundary(t), boundary(t + 1)};
}

}  // namespace shearcell
