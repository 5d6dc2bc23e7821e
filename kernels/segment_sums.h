#pragma once
// The per-grain sums of the pair forces, formed in the pair pass segment by segment (grains of
// kForceSegment consecutive slots) while the forces are in L1: per grain, its terms of the pairs
// within its segment, in an order fixed by the slots alone; the terms of pairs between segments
// ("far" pairs) go to records of their own, which the grain pass adds (integrate.h). One writer
// and one order per segment, whatever the thread split.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace shearcell {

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

}  // namespace shearcell
