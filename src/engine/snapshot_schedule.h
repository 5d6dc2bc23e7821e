#pragma once
// When the vortex snapshots are taken within the measured window: always `analysis.snapshots` of
// them, whether frames are saved or not. With at least that many frames, a seeded random choice
// among the frame strains, so `shearcell analyze` on the frames picks the same ones and reproduces
// the online vortex statistics exactly; with fewer, every frame and seeded random strains for the
// rest; without frames, seeded random strains. The generator is seeded from run.seed alone (not
// the run's own stream), so the choice can be remade offline.
#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

namespace shearcell {

/// The frame strains relative to the start of the measured window: 0, i, 2i, ... below the window's
/// end by at least half an interval (so round-off never decides whether a last frame exists). The
/// run driver writes frame k at the first step whose strain reaches the window start plus entry k.
inline std::vector<double> frame_strains(double measure_strain, double frame_interval) {
  std::vector<double> s;
  for (std::int64_t k = 0;; ++k) {
    const double offset = static_cast<double>(k) * frame_interval;
    if (offset > measure_strain - 0.5 * frame_interval) break;
    s.push_back(offset);
  }
  return s;
}

/// Indices of `count` of `candidates` items (all of them when fewer), ascending, seeded.
inline std::vector<std::int64_t> choose_snapshots(std::int64_t candidates, std::int64_t count,
                                                  std::uint64_t seed) {
  std::vector<std::int64_t> index(static_cast<std::size_t>(candidates));
  for (std::int64_t k = 0; k < candidates; ++k) index[k] = k;
  if (count < candidates) {
    std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
    for (std::int64_t k = 0; k < count; ++k) {  // partial Fisher–Yates with our own uniform map
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      const auto pick = k + static_cast<std::int64_t>(u * static_cast<double>(candidates - k));
      std::swap(index[k], index[pick]);
    }
    index.resize(count);
  }
  std::sort(index.begin(), index.end());
  return index;
}

/// Seeded random strains in [0, measure_strain), ascending (no frames saved).
inline std::vector<double> random_snapshot_strains(double measure_strain, std::int64_t count,
                                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::vector<double> s(static_cast<std::size_t>(count));
  for (auto& v : s) v = static_cast<double>(rng() >> 11) * 0x1.0p-53 * measure_strain;
  std::sort(s.begin(), s.end());
  return s;
}

/// The snapshots of a window: their strains from the window's start, ascending, and for each the
/// index of the frame it coincides with (-1 for none).
struct SnapshotPlan {
  std::vector<double> strains;
  std::vector<std::int64_t> frames;
};

inline SnapshotPlan plan_snapshots(double measure_strain, const std::vector<double>& frame_strains,
                                   std::int64_t count, std::uint64_t seed) {
  SnapshotPlan plan;
  const auto frames = static_cast<std::int64_t>(frame_strains.size());
  for (std::int64_t k : choose_snapshots(frames, count, seed)) {
    plan.strains.push_back(frame_strains[k]);
    plan.frames.push_back(k);
  }
  if (frames >= count) return plan;
  // Fewer frames than snapshots: the rest at random strains, merged in order (a frame first at a
  // tie, so the frame's snapshot keeps its frame index).
  const std::vector<double> extra = random_snapshot_strains(measure_strain, count - frames, seed);
  SnapshotPlan merged;
  std::size_t a = 0, b = 0;
  while (a < plan.strains.size() || b < extra.size()) {
    if (b == extra.size() || (a < plan.strains.size() && plan.strains[a] <= extra[b])) {
      merged.strains.push_back(plan.strains[a]);
      merged.frames.push_back(plan.frames[a++]);
    } else {
      merged.strains.push_back(extra[b++]);
      merged.frames.push_back(-1);
    }
  }
  return merged;
}

}  // namespace shearcell
