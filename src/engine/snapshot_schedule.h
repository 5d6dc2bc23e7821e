#pragma once
// When the vortex snapshots are taken within the measured window: always `analysis.snapshots` of
// them, whether frames are saved or not. With at least that many frames, a seeded random choice
// among the frame strains, so `shearcell analyze` on the frames picks the same ones and reproduces
// the online vortex statistics exactly; with fewer, every frame and seeded random strains for the
// rest; without frames, seeded random strains. The generator is seeded from run.seed alone (not
// the run's own stream), so the choice can be remade offline. A window lengthened on resume
// (plan_window_snapshots) repeats that choice over each further stretch of the length it was laid
// out with, so the spacing of the snapshots is the same throughout.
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

/// The snapshots of a window laid out with length `layout_strain` and run to `window_strain`
/// (>= layout_strain): stretch j covers the window offsets [j L, (j + 1) L) and is planned as a
/// window of its own of length L (the frames past (j L - i/2) up to ((j + 1) L - i/2), the same
/// count, the seed advanced by j), then cut at the window's end (its frames, or strains below
/// window_strain), all in strain order. Stretch 0 is plan_snapshots(layout_strain, ...) exactly,
/// and the plan of a longer window holds every snapshot of a shorter one's, so a window
/// lengthened at any point plans the same snapshots. `frame_interval` 0: no frames.
inline SnapshotPlan plan_window_snapshots(double layout_strain, double window_strain,
                                          double frame_interval, std::int64_t count,
                                          std::uint64_t seed) {
  const std::vector<double> window_frames =
      frame_interval > 0 ? frame_strains(window_strain, frame_interval) : std::vector<double>{};
  const auto window_frame_count = static_cast<std::int64_t>(window_frames.size());
  SnapshotPlan plan;
  std::int64_t first_frame = 0;  // the first frame of the stretch, by its index in the window
  for (std::int64_t j = 0;; ++j) {
    const double start = static_cast<double>(j) * layout_strain;
    if (j > 0 && !(start < window_strain)) break;
    // This stretch's frames: those of an unbounded window at or below its end less half an
    // interval (frame_strains' rule), by index.
    std::int64_t end_frame = first_frame;
    if (frame_interval > 0) {
      const double last = static_cast<double>(j + 1) * layout_strain - 0.5 * frame_interval;
      while (static_cast<double>(end_frame) * frame_interval <= last) ++end_frame;
    }
    const std::uint64_t stretch_seed = seed + static_cast<std::uint64_t>(j) * 0x9e3779b97f4a7c15ULL;
    SnapshotPlan stretch;
    for (std::int64_t k : choose_snapshots(end_frame - first_frame, count, stretch_seed)) {
      const std::int64_t frame = first_frame + k;
      stretch.strains.push_back(static_cast<double>(frame) * frame_interval);
      stretch.frames.push_back(frame);
    }
    std::vector<double> extra;
    if (end_frame - first_frame < count)
      for (double s :
           random_snapshot_strains(layout_strain, count - (end_frame - first_frame), stretch_seed))
        extra.push_back(start + s);
    // Merged in order, a frame first at a tie; cut at the window's end.
    std::size_t a = 0, b = 0;
    while (a < stretch.strains.size() || b < extra.size()) {
      if (b == extra.size() || (a < stretch.strains.size() && stretch.strains[a] <= extra[b])) {
        if (stretch.frames[a] < window_frame_count) {
          plan.strains.push_back(window_frames[static_cast<std::size_t>(stretch.frames[a])]);
          plan.frames.push_back(stretch.frames[a]);
        }
        ++a;
      } else {
        if (j == 0 || extra[b] < window_strain) {  // the laid-out stretch is never cut
          plan.strains.push_back(extra[b]);
          plan.frames.push_back(-1);
        }
        ++b;
      }
    }
    first_frame = end_frame;
  }
  // A stretch's first frames may lie below the previous stretch's last random strains: in
  // strain order throughout, a frame first at a tie (a single stretch is in that order already).
  std::vector<std::size_t> order(plan.strains.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (plan.strains[a] != plan.strains[b]) return plan.strains[a] < plan.strains[b];
    return plan.frames[a] >= 0 && plan.frames[b] < 0;
  });
  SnapshotPlan sorted;
  for (std::size_t k : order) {
    sorted.strains.push_back(plan.strains[k]);
    sorted.frames.push_back(plan.frames[k]);
  }
  return sorted;
}

}  // namespace shearcell
