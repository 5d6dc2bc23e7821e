#pragma once
// The grain view: the grains as the pair loop reads them, one record per grain, written by the
// grain pass as it moves the grains (integrate.h) and read by the pair loop's first stage
// (pair_loop.h) with one or two vector loads per grain, transposed in registers to one field per
// vector (on Zen, gathers from the grain arrays cost more than twice as much).
#include <cstddef>
#include <cstdint>

#include "kernels/simd.h"

namespace shearcell {

/// The grain view: per grain, the values the pair loop reads, in one record of `stride` doubles:
/// x, y and the velocity estimate (vx, vy), then for frictional laws omega, the radius and two
/// unused slots (64 bytes); a frictionless record is those first four alone (32 bytes: half the
/// loads, a third of the shuffles, half the cache). The grain pass writes it as it moves the
/// grains (integrate.h).
struct GrainView {
  static constexpr std::size_t stride(bool friction) { return friction ? 8 : 4; }
  enum Field { kX = 0, kY, kVx, kVy, kOmega, kRadius };
};

namespace detail {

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

}  // namespace shearcell
