#pragma once
// The two passes of a step run over the step's thread team (thread_team.h: OpenMP's threads, held
// in one region by the run driver, as many as the region has or OpenMP is set to use): the pair
// pass by force segment and the grain pass by grain block, both as work units shared out by
// WorkShares. The step (simulation.cpp), the benchmarks and the kernel tests call these same
// functions.
//
// Every result is independent of the thread count and of which thread ran which unit: the pair
// forces and the per-grain sums have one writer and a fixed order (segment_sums.h), and the
// reductions (contact virial, kinetic sums) are formed per unit and summed here in unit order.
// So runs under the normal-stress servo, which feeds the virial back into H, are bit-identical
// for any thread count as well.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "kernels/integrate.h"
#include "kernels/pair_pass.h"
#include "kernels/range_split.h"
#include "kernels/segment_sums.h"
#include "src/core/aligned_vector.h"
#include "src/engine/thread_team.h"
#include "src/engine/work_shares.h"

namespace shearcell {

/// What the passes keep between calls: the shares, the per-unit reductions and each thread's
/// pair-force ring and term records (allocated once, grown when a list needs more).
struct PassScratch {
  WorkShares shares;
  std::vector<PairSums> segment_sums;
  std::vector<GrainSums> unit_sums;
  /// Per thread: the three arrays of its PairForceRing, 2 x ring_size doubles each, then its
  /// term records, term_doubles doubles (64-byte aligned, as ring_size is a multiple of the pair
  /// block).
  std::vector<AlignedVector<double>> rings;
  std::size_t ring_size = 0, term_doubles = 0;

  /// Thread t's ring; ensure_rings(threads, ...) must have been called.
  PairForceRing ring(int t) {
    double* base = rings[static_cast<std::size_t>(t)].data();
    return {base, base + 2 * ring_size, base + 4 * ring_size, ring_size, base + 6 * ring_size};
  }
  /// Rings of at least `size` pairs (pair_ring_size) with `terms` doubles of term records
  /// (segment_term_records times the record size) for `threads` threads.
  void ensure_rings(int threads, std::size_t size, std::size_t terms) {
    if (size > ring_size || terms > term_doubles) {
      ring_size = std::max(size, ring_size);
      term_doubles = std::max(terms, term_doubles);
      rings.clear();
    }
    while (rings.size() < static_cast<std::size_t>(threads))
      rings.emplace_back(6 * ring_size + term_doubles, 0.0);
  }
};

/// Runs work(t, first, last) over every run of units the shares hand out, on `threads` threads
/// of the step's ThreadTeam (the shares reset for that many); t is the thread running the run.
/// One thread runs the work directly, with no region and no handoff.
template <class Work>
void run_shares(WorkShares& shares, int threads, const Work& work) {
  ThreadTeam::shared().run(threads, [&](int t) {
    std::size_t first = 0, last = 0;
    while (shares.next(t, first, last)) work(t, first, last);
  });
}

/// Grains per work unit of the grain pass: one block of integrate_grains (a multiple of 16, so
/// every unit starts its SIMD loops on an aligned grain).
inline constexpr std::size_t kGrainUnit = detail::kGrainBlock;
static_assert(kGrainUnit % 16 == 0);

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

/// The pair pass: every force segment's pair forces and near sums; the contact sums of a sampled
/// step. The shares start balanced by pair count (segment_share).
template <class Law, class Real, bool kSample>
PairSums run_pair_pass_units(const LeesEdwardsBox& box, const ContactParameters& law, double dt,
                             const PairForceInput& in, const PairForceOutput& out,
                             const SegmentSums& sums, const std::int64_t* row_start,
                             std::size_t grain_count, PassScratch& scratch) {
  const std::size_t segments = force_segment_count(grain_count);
  const int threads = ThreadTeam::shared().threads();
  scratch.shares.reset(threads, [&](int k) {
    return k >= threads ? segments : segment_share(row_start, grain_count, k, threads).first;
  });
  if constexpr (kSample) scratch.segment_sums.assign(segments, PairSums{});
  PairSums* per_segment = scratch.segment_sums.data();
  scratch.ensure_rings(threads, pair_ring_size(row_start, grain_count),
                       kFarRecord<Law::kFriction> * segment_term_records(sums.far_start, segments));
  run_shares(scratch.shares, threads, [&](int t, std::size_t first, std::size_t last) {
    const PairForceRing ring = scratch.ring(t);
    if constexpr (kSample) {
      // One call per segment, so each segment's contact sums are its own.
      for (std::size_t s = first; s < last; ++s)
        per_segment[s] = compute_segment_forces<Law, Real, true>(box, law, dt, in, out, row_start,
                                                                 grain_count, s, s + 1, sums, ring);
    } else {
      // Pair blocks run on across the run's segments.
      compute_segment_forces<Law, Real, false>(box, law, dt, in, out, row_start, grain_count, first,
                                               last, sums, ring);
    }
  });
  PairSums total;
  if constexpr (kSample)
    for (std::size_t s = 0; s < segments; ++s) total += per_segment[s];
  return total;
}

/// The grain pass over blocks of kGrainUnit grains; the shares start equal.
template <bool kFriction, bool kSample>
GrainSums run_grain_pass_units(const GrainPassControl& c, const GrainPassInput& in,
                               const GrainPassState& s, std::size_t grain_count,
                               PassScratch& scratch) {
  const std::size_t units = (grain_count + kGrainUnit - 1) / kGrainUnit;
  const int threads = ThreadTeam::shared().threads();
  scratch.shares.reset(threads, [&](int k) { return split_point(units, k, threads); });
  scratch.unit_sums.assign(units, GrainSums{});
  GrainSums* per_unit = scratch.unit_sums.data();
  run_shares(scratch.shares, threads, [&](int, std::size_t first, std::size_t last) {
    // Sampled steps sum the kinetic terms per unit (a fixed order); otherwise only the maximum
    // displacement and the crossing count are used, whose totals do not depend on the grouping.
    const std::size_t step = kSample ? 1 : last - first;
    for (std::size_t u = first; u < last; u += step) {
      const std::size_t lo = u * kGrainUnit;
      const std::size_t hi = std::min(grain_count, (u + step) * kGrainUnit);
      per_unit[u] = integrate_grains<kFriction, kSample>(c, in, s, lo, hi);
    }
  });
  GrainSums total;
  for (std::size_t u = 0; u < units; ++u) total += per_unit[u];
  return total;
}

}  // namespace shearcell
