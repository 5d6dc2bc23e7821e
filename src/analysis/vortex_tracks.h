#pragma once
// Vortex tracks: the vortices of frames taken every `interval` strain, matched from frame to frame
// by the grains they share, and the statistics of the tracks (lifetime, rotation, drift) and of the
// grains' stays in them (the steps of the random walk across the flow).
//
// Matching (frame k-1 -> k), with shared(p, c) the grains vortex p of k-1 and vortex c of k have in
// common (a grain held by several vortices counts in each):
// - c's predecessor is the p it shares most grains with (ties: the lowest p), if
//   shared >= overlap |c|; p's successor is the c it shares most with (ties: the lowest c), if
//   shared >= overlap |p|.
// - c continues p's track when p is c's predecessor; of several c with the same predecessor, the
//   one sharing most grains with it (ties: the lowest c) continues, the others start new tracks
//   and count as splits (claimants - 1 per p). A c that is the successor of several p counts as
//   merges (successors' p - 1 per c).
// - births: the tracks started at frame k (splits included); deaths: the tracks of k-1 not
//   continued (merged-away vortices included).
//
// Per vortex and frame: its size, its centre of mass (equal weights, minimum images about its
// first grain), the velocity of its centre relative to the mean flow there (drift), and its
// rigid-body rotation rate about the centre, omega = sum r x (v - v_cm) / sum |r|^2 (the
// least-squares rigid rotation of its grains' velocities); the mean flow's is -gamma_dot / 2.
//
// Lifetime of a track: the frames it was seen in times `interval` (strain). Tracks present in the
// first frame (their birth unseen) are left out of the lifetime statistics; tracks alive in the
// last frame are censored. The lifetime is the Kaplan–Meier mean restricted to the longest
// observed lifetime (deaths before censorings at equal times), with a delete-one-block jackknife
// error over `blocks` blocks of tracks by birth frame; beside it the mean of completed tracks and
// the censored fraction.
//
// Random-walk steps: a grain belongs to the track of the largest vortex holding it. A stay is a
// run of consecutive frames in one track; its step is the grain's own y displacement from the
// first frame of the stay to the last. Stays that began in the first frame or last to the last
// frame are left out (not completed). s = RMS of the completed steps, its error from `blocks`
// blocks of stays by end frame (s per block, standard error of their mean).
#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/vortices.h"

namespace shearcell {

struct VortexTrackOptions {
  double interval = 0.05;            ///< strain between frames
  double overlap = 0.5;              ///< fraction of a vortex's grains a link needs
  std::int64_t expected_frames = 1;  ///< sets the time blocks of the errors
  std::int64_t blocks = 10;
};

/// The links between two consecutive frames' vortices (see the header comment).
struct FrameMatch {
  std::vector<std::int32_t>
      predecessor;  ///< per vortex of the new frame: the vortex it continues, or -1
  std::int64_t births = 0, deaths = 0, merges = 0, splits = 0;
};

/// One vortex's rigid-body motion.
struct VortexMotion {
  double centre_x = 0, centre_y = 0;  ///< in the cell
  double drift_vx = 0, drift_vy = 0;  ///< centre velocity minus the mean flow at the centre
  double rotation_rate = 0;           ///< omega, about the centre (counter-clockwise positive)
};

struct VortexTrackResult {
  std::int64_t frames = 0;
  std::int64_t tracks = 0;                ///< all tracks, left-censored included
  std::int64_t lifetime_tracks = 0;       ///< tracks born in the window
  std::int64_t censored_tracks = 0;       ///< of which alive in the last frame
  double lifetime = 0, lifetime_err = 0;  ///< Kaplan–Meier restricted mean, strain
  double completed_lifetime = 0, completed_lifetime_err = 0;  ///< mean of completed tracks
  double censored_fraction = 0;
  double strain_covered = 0;  ///< (frames - 1) interval
  std::int64_t births = 0, deaths = 0, merges = 0, splits = 0;
  double rotation_rate = 0, rotation_rate_err = 0;  ///< mean omega over observations, 1/t_i
  double drift_speed = 0, drift_speed_err = 0;      ///< mean |drift velocity|, d/t_i
  std::int64_t steps = 0;                           ///< completed stays
  double step_rms = 0, step_rms_err = 0;            ///< s, in d
};

class VortexTracker {
 public:
  /// std::invalid_argument for a non-positive interval, blocks or frames, or overlap outside (0,
  /// 1].
  VortexTracker(std::size_t grains, const VortexTrackOptions& options);

  /// One frame, all by grain index: positions in the cell, lab-frame velocities, each grain's own
  /// accumulated y displacement, the frame's vortices and each grain's largest vortex (-1: none).
  void add_frame(std::span<const double> x, std::span<const double> y, std::span<const double> vx,
                 std::span<const double> vy, std::span<const double> displacement_y,
                 const LeesEdwardsBox& box, const VortexSets& vortices,
                 std::span<const std::int32_t> grain_label);

  VortexTrackResult result() const;
  /// More frame blocks after the last, for a lengthened window: frame f then falls in block
  /// min(blocks - 1, f B / expected_frames), B the laid-out count, so blocks keep their width.
  void extend_blocks(std::int64_t blocks) { blocks_ = std::max(blocks_, blocks); }
  const VortexTrackOptions& options() const { return options_; }
  std::int64_t frames() const { return frames_; }

  /// Per observation (a vortex in a frame): track, frame, size, centre_x, centre_y, drift_vx,
  /// drift_vy, rotation_rate; kObservationColumns values each, observation-major.
  static constexpr std::size_t kObservationColumns = 8;
  std::vector<double> observations() const;
  /// Per track: first frame, last frame, 1 if present in the first frame, 1 if alive in the last.
  std::vector<std::int64_t> track_table() const;
  /// Completed stays' steps, in d.
  const std::vector<double>& steps() const { return step_; }

  static FrameMatch match(const VortexSets& previous, const VortexSets& current, std::size_t grains,
                          double overlap);
  static VortexMotion rigid_motion(std::span<const std::int32_t> members, std::span<const double> x,
                                   std::span<const double> y, std::span<const double> vx,
                                   std::span<const double> vy, const LeesEdwardsBox& box);
  /// Kaplan–Meier mean restricted to the longest lifetime; NaN without lifetimes.
  static double restricted_mean_lifetime(std::span<const double> lifetime,
                                         std::span<const std::uint8_t> censored);

  /// Checkpoint: names every member that future results depend on, under keys prefix + name,
  /// through `archive` (a SavingArchive or LoadingArchive of src/engine/state_archive.h: any class
  /// with their `reals`, `integers` and `kLoading`). Loading expects a tracker built with the same
  /// grains and options and throws std::invalid_argument when the checkpoint's layout or array
  /// sizes differ from its own; the archive reports missing keys. After a failed load the tracker
  /// is to be discarded.
  template <class Archive>
  void visit(Archive& archive, const std::string& prefix) {
    std::vector<std::int64_t> layout = checkpoint_layout();
    std::vector<double> options = {options_.interval, options_.overlap};
    archive.integers(prefix + "layout", layout);
    archive.reals(prefix + "options", options);
    if constexpr (Archive::kLoading) check_checkpoint_layout(layout, options);
    std::vector<std::int64_t> counters = {frames_, births_, deaths_, merges_, splits_};
    archive.integers(prefix + "counters", counters);
    archive.integers(prefix + "track_first", track_first_);
    archive.integers(prefix + "track_last", track_last_);
    archive.integers(prefix + "previous_offsets", previous_offsets_);
    archive.integers(prefix + "previous_grains", previous_grains_);
    archive.integers(prefix + "previous_track", previous_track_);
    archive.integers(prefix + "member_track", member_track_);
    archive.integers(prefix + "member_first_frame", member_first_frame_);
    archive.reals(prefix + "member_first_y", member_first_y_);
    archive.reals(prefix + "member_last_y", member_last_y_);
    archive.reals(prefix + "steps", step_);
    archive.integers(prefix + "step_end_frame", step_end_frame_);
    archive.integers(prefix + "observation_track", observation_track_);
    archive.integers(prefix + "observation_frame", observation_frame_);
    archive.integers(prefix + "observation_size", observation_size_);
    archive.reals(prefix + "observation_motion", observation_motion_);
    if constexpr (Archive::kLoading) restore_checkpoint_counters(counters);
  }

 private:
  std::int64_t block_of(std::int64_t frame) const;
  /// Grains, blocks, expected frames.
  std::vector<std::int64_t> checkpoint_layout() const;
  void check_checkpoint_layout(const std::vector<std::int64_t>& layout,
                               const std::vector<double>& options) const;
  /// Checks the loaded arrays' sizes against each other and the grains, then sets the counters.
  void restore_checkpoint_counters(const std::vector<std::int64_t>& counters);

  VortexTrackOptions options_;
  std::size_t grains_;
  std::int64_t blocks_;  ///< options_.blocks, or more after extend_blocks

  // State (checkpointed).
  std::int64_t frames_ = 0;
  std::int64_t births_ = 0, deaths_ = 0, merges_ = 0, splits_ = 0;
  std::vector<std::int64_t> track_first_, track_last_;
  std::vector<std::int32_t> previous_offsets_, previous_grains_;  ///< the last frame's vortices
  std::vector<std::int64_t> previous_track_;                      ///< their tracks
  std::vector<std::int64_t> member_track_;                        ///< per grain, -1: none
  std::vector<std::int64_t> member_first_frame_;
  std::vector<double> member_first_y_, member_last_y_;
  std::vector<double> step_;                  ///< completed stays
  std::vector<std::int64_t> step_end_frame_;  ///< their last frame
  std::vector<std::int64_t> observation_track_, observation_frame_, observation_size_;
  std::vector<double> observation_motion_;  ///< 5 per observation: VortexMotion's fields
};

}  // namespace shearcell
