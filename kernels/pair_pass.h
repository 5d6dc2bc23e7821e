#pragma once
// The pair pass of the step: the pair loop (pair_loop.h) over the pairs of a run of force
// segments, each block's forces into the thread's ring buffer, and each segment's sums
// (segment_sums.h) formed from the ring as soon as its last pair is done. No per-pair force
// reaches memory unless the list stores them on request.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "kernels/contact_law.h"
#include "kernels/lees_edwards.h"
#include "kernels/pair_loop.h"
#include "kernels/segment_sums.h"

namespace shearcell {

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
  const LawParameters<Law, Real> c(law, dt);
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
  // sum_next() advances `next`.
  while (next < segment_end) sum_next();  // NOLINT(bugprone-infinite-loop)
  return detail::to_sums<kSample>(acc);
}

}  // namespace shearcell
