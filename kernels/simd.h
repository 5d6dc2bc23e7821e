#pragma once
// The SIMD primitives the pair pass is built from: block square roots, and the AVX-512 shuffles
// that move grain records between rows (one grain per register, grain_view.h) and columns (one
// field per register, the pair loop's stage buffers). Each has a plain form for builds without
// the instruction set; every form gives the same bits (a shuffle moves values, and the hardware
// square root is correctly rounded, as std::sqrt is).
#include <cmath>
#include <cstddef>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace shearcell::detail {

/// v[k] = sqrt(v[k]) for k < n, n a multiple of 16 and v 64-byte aligned. SIMD instructions, not
/// std::sqrt: std::sqrt may set errno, and with errno semantics (the build does not pass
/// -fno-math-errno) GCC vectorises no loop that calls it.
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

}  // namespace shearcell::detail
