#pragma once
// The analyses of the measured window computed during the run, without saved frames: the MSD
// across the flow (a sample about every contact duration) and the vortex statistics (Delaunay,
// jammed triangles, g(r), l) at the snapshot strains. All state is checkpointed.
#include <memory>
#include <optional>
#include <vector>

#include "src/analysis/delaunay.h"
#include "src/analysis/msd.h"
#include "src/analysis/pair_correlation.h"
#include "src/analysis/vortex_tracks.h"
#include "src/analysis/vortices.h"
#include "src/engine/scene.h"
#include "src/engine/simulation.h"
#include "src/engine/snapshot_schedule.h"
#include "src/engine/state_archive.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {

/// One snapshot's vortices into the running statistics (shared by the online and offline paths).
class VortexAnalysis {
 public:
  /// radius_by_id: the grains' radii in d, needed when analysis.jamming_threshold is "touching".
  VortexAnalysis(const SceneConfig& config, const LeesEdwardsBox& box_at_start,
                 std::span<const double> radius_by_id);
  /// `step` and `frame` (the snapshot's index among the saved frames, -1 when it is none) name
  /// the snapshot in the labels written to run.h5.
  void add(std::span<const double> x, std::span<const double> y, std::span<const double> vx,
           std::span<const double> vy, const LeesEdwardsBox& box, std::int64_t step,
           std::int64_t frame);
  bool touching() const { return !touching_radius_.empty(); }
  VortexStatistics statistics;
  PairCorrelationAccumulator pair_correlation;
  /// Per snapshot, per grain in id order: its vortex label (0 the largest), -1 outside any vortex;
  /// snapshot-major. With the snapshots' steps and frame indices.
  std::vector<std::int64_t> labels, label_steps, label_frames;

 private:
  PeriodicDelaunay delaunay_;
  VortexDetector detector_;
  std::vector<double> touching_radius_;  ///< by id; empty: the threshold is over all edges
};

/// The vortex tracks: the vortices of a frame every analysis.track_interval strain, detected as
/// the snapshots' are, into the tracker.
class VortexTrackAnalysis {
 public:
  /// Its frames' blocks laid out over a window of `layout_strain`.
  VortexTrackAnalysis(const SceneConfig& config, std::span<const double> radius_by_id,
                      double layout_strain);
  void add(std::span<const double> x, std::span<const double> y, std::span<const double> vx,
           std::span<const double> vy, std::span<const double> displacement_y,
           const LeesEdwardsBox& box);
  VortexTracker tracker;

 private:
  PeriodicDelaunay delaunay_;
  VortexDetector detector_;
  std::vector<double> touching_radius_;  ///< by id; empty: the threshold is over all edges
};

/// The tracks' summary keys and /analysis/vortex_tracks arrays.
void report_tracks(const VortexTrackAnalysis& tracks, double shear_rate, const UserUnits& units,
                   io::SummaryJson& summary, io::H5mdWriter* writer);

/// The grains' radii (d) in id order.
std::vector<double> radius_by_id(const Simulation& sim);

/// Writes the MSD and vortex results (summary keys, and /analysis arrays when `writer` is given),
/// for either path.
void report_analysis(const std::optional<MsdResult>& msd, const VortexAnalysis* vortices,
                     double shear_rate, const UserUnits& units, io::SummaryJson& summary,
                     io::H5mdWriter* writer);

class OnlineAnalysis {
 public:
  /// The analyses of a window laid out with length `layout_strain` (the MSD's lags, the snapshot
  /// spacing and the blocks of every error), lengthened to `window_strain` (>= layout_strain:
  /// extend_to's layout, without planning snapshots: a checkpoint being loaded holds the plan).
  OnlineAnalysis(const Scene& scene, const Simulation& sim, double layout_strain,
                 double window_strain);
  /// At the start of the measured window.
  void start(const Simulation& sim);
  /// True when after_step has work at this step of the measured window (an MSD sample, a track
  /// frame, a snapshot); at other steps it does nothing. That work opens OpenMP regions, so the
  /// run driver does it outside the step's hold of the threads (thread_team.h).
  bool parallel_work_due(const Simulation& sim) const;
  /// After a step of the measured window; does nothing unless parallel_work_due.
  void after_step(const Simulation& sim);
  /// Lengthens the window to `window_strain` (a resumed run): the MSD takes origins up to the new
  /// end, the blocks of the errors continue at their width, and the snapshots of the further
  /// stretches are planned (plan_window_snapshots) after those already taken. Shorter: nothing.
  void extend_to(double window_strain);
  /// After extend_to on a loaded state: the snapshots and tracking frames whose strain the run
  /// has already reached, taken from that state (the MSD's sample of this step was taken).
  void take_due_snapshots(const Simulation& sim);
  void report(io::SummaryJson& summary, io::H5mdWriter& writer) const;

  template <class A>
  void visit(A& a) {
    a.integer("analysis/start_step", start_step_);
    a.real("analysis/start_strain", start_strain_);
    a.integer("analysis/next_snapshot", next_snapshot_);
    a.reals("analysis/snapshot_strains", snapshot_strains_);
    // g(r)'s range was set by the cell at the start of the window: rebuild it from there.
    a.real("analysis/start_length", start_box_.length);
    a.real("analysis/start_height", start_box_.height);
    if constexpr (A::kLoading) {
      if (vortices_) {
        vortices_ = std::make_unique<VortexAnalysis>(scene_.config, start_box_, radius_by_id(sim_));
        extend_layout();
      }
    }
    if (msd_) msd_->visit(a, "analysis/msd/");
    if (vortices_) {
      vortices_->statistics.visit(a, "analysis/vortices/");
      vortices_->pair_correlation.visit(a, "analysis/g/");
    }
    a.integers("analysis/snapshot_frames", snapshot_frames_);
    if (vortices_) {
      a.integers("analysis/vortices/labels", vortices_->labels);
      a.integers("analysis/vortices/label_steps", vortices_->label_steps);
      a.integers("analysis/vortices/label_frames", vortices_->label_frames);
    }
    // Only with tracking on, so checkpoints of runs without it keep the fields they always had.
    if (tracks_) {
      a.integer("analysis/next_track_frame", next_track_frame_);
      if constexpr (A::kLoading) {
        tracks_ = std::make_unique<VortexTrackAnalysis>(scene_.config, radius_by_id(sim_),
                                                        layout_strain_);
        extend_layout();
      }
      tracks_->tracker.visit(a, "analysis/tracks/");
    }
  }

 private:
  void gather_by_id(const Simulation& sim);
  /// The snapshots of a window of `window_strain` (plan_window_snapshots).
  SnapshotPlan window_plan(double window_strain) const;
  /// The accumulators' blocks and the MSD's origins for window_strain_ (no-ops when they have
  /// them).
  void extend_layout();
  /// The vortex snapshots and tracking frames due at this step.
  void take_snapshots(const Simulation& sim);
  const Scene& scene_;
  const Simulation& sim_;
  double layout_strain_;  ///< the window as laid out (RunContext::window_layout_strain)
  double window_strain_;  ///< as lengthened
  std::optional<MsdAccumulator> msd_;
  std::unique_ptr<VortexAnalysis> vortices_;
  std::unique_ptr<VortexTrackAnalysis> tracks_;
  std::int64_t next_track_frame_ = 0;
  std::int64_t start_step_ = 0;
  double start_strain_ = 0;
  LeesEdwardsBox start_box_;
  std::int64_t next_snapshot_ = 0;
  std::vector<double> snapshot_strains_;       ///< relative to the start of the window
  std::vector<std::int64_t> snapshot_frames_;  ///< each snapshot's frame index, -1 without frames
  std::vector<double> x_, y_, vx_, vy_, dy_;
  AlignedVector<double> fvx_, fvy_, fw_;
};

}  // namespace shearcell
