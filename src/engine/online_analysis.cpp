#include "src/engine/online_analysis.h"

#include <algorithm>
#include <cmath>

#include "src/engine/run_file_units.h"
#include "src/engine/snapshot_schedule.h"

namespace shearcell {
namespace {

PairCorrelationOptions pair_options(const SceneConfig& c, const LeesEdwardsBox& box,
                                    std::int64_t grains) {
  PairCorrelationOptions o;
  // Minimum images are unique below half the smaller side; the servo may shrink H a little.
  o.r_max = 0.49 * std::min(box.length, box.height);
  o.bin_width = c.analysis.bin_width;
  o.self_pairs = c.analysis.self_pairs;
  o.weight = c.analysis.pair_weight == "count" ? PairWeight::Count : PairWeight::Probability;
  o.distance =
      c.analysis.pair_distance == "contact" ? PairDistance::Contact : PairDistance::Centres;
  o.expected_snapshots = c.analysis.snapshots;
  o.exact_within = c.analysis.exact_pairs_within;
  o.near_every = c.analysis.near_pair_interval;
  o.far_pairs = c.analysis.far_pairs == "counted" ? FarPairs::Counted : FarPairs::Homogeneous;
  o.reference_every = reference_interval(grains, c.analysis.snapshots, c.analysis.reference_pairs);
  return o;
}

}  // namespace

std::vector<double> radius_by_id(const Simulation& sim) {
  const Grains& g = sim.grains;
  std::vector<double> r;
  gather_in_id_order(g, g.radius, r);
  return r;
}

VortexAnalysis::VortexAnalysis(const SceneConfig& config, const LeesEdwardsBox& box_at_start,
                               std::span<const double> radius_by_id)
    : pair_correlation(
          pair_options(config, box_at_start, static_cast<std::int64_t>(radius_by_id.size()))) {
  if (config.analysis.jamming_threshold == "touching")
    touching_radius_ = std::vector<double>(radius_by_id.begin(), radius_by_id.end());
}

void VortexAnalysis::add(std::span<const double> x, std::span<const double> y,
                         std::span<const double> vx, std::span<const double> vy,
                         const LeesEdwardsBox& box, std::int64_t step, std::int64_t frame) {
  const PeriodicTriangulation& t = delaunay_.triangulate(x, y, box);
  detector_.detect(x, y, vx, vy, box, t, touching_radius_);
  statistics.add(detector_);
  pair_correlation.add_snapshot(x, y, box, detector_.vortex_sets());
  const auto grain_label = detector_.grain_label();
  labels.insert(labels.end(), grain_label.begin(), grain_label.end());
  label_steps.push_back(step);
  label_frames.push_back(frame);
}

namespace {

/// Tracking frames in a window of `window_strain`: one every interval from its start.
std::int64_t tracking_frames(double window_strain, double interval) {
  return static_cast<std::int64_t>(std::floor(window_strain / interval + 1e-9)) + 1;
}

VortexTrackOptions track_options(const SceneConfig& c, double layout_strain) {
  VortexTrackOptions o;
  o.interval = c.analysis.track_interval;
  o.overlap = c.analysis.track_overlap;
  o.expected_frames = tracking_frames(layout_strain, o.interval);
  return o;
}

/// Blocks of `laid_out` for `items` items when `expected` of them fill the laid-out blocks (item
/// k in block k laid_out / expected): at least the laid-out count.
std::int64_t blocks_for(std::int64_t items, std::int64_t expected, std::int64_t laid_out) {
  if (items <= expected) return laid_out;
  return std::max(laid_out, (items - 1) * laid_out / expected + 1);
}

}  // namespace

VortexTrackAnalysis::VortexTrackAnalysis(const SceneConfig& config,
                                         std::span<const double> radius_by_id, double layout_strain)
    : tracker(radius_by_id.size(), track_options(config, layout_strain)) {
  if (config.analysis.jamming_threshold == "touching")
    touching_radius_ = std::vector<double>(radius_by_id.begin(), radius_by_id.end());
}

void VortexTrackAnalysis::add(std::span<const double> x, std::span<const double> y,
                              std::span<const double> vx, std::span<const double> vy,
                              std::span<const double> displacement_y, const LeesEdwardsBox& box) {
  const PeriodicTriangulation& t = delaunay_.triangulate(x, y, box);
  detector_.detect(x, y, vx, vy, box, t, touching_radius_);
  tracker.add_frame(x, y, vx, vy, displacement_y, box, detector_.vortex_sets(),
                    detector_.grain_label());
}

OnlineAnalysis::OnlineAnalysis(const Scene& scene, const Simulation& sim, double layout_strain,
                               double window_strain)
    : scene_(scene), sim_(sim), layout_strain_(layout_strain), window_strain_(window_strain) {
  const SceneConfig& c = scene.config;
  const std::size_t n = sim.grains.size();
  if (c.analysis.msd) {
    MsdOptions o;
    o.sample_interval = static_cast<double>(scene.msd_steps) * sim.parameters().dt;
    o.window_length = layout_strain / scene.shear_rate;
    o.shear_rate = scene.shear_rate;
    o.fit_from = c.analysis.fit_from;
    msd_.emplace(n, o);
  }
  start_box_ = sim.box;
  if (c.analysis.vortices)
    vortices_ = std::make_unique<VortexAnalysis>(c, start_box_, radius_by_id(sim));
  if (c.analysis.tracking)
    tracks_ = std::make_unique<VortexTrackAnalysis>(c, radius_by_id(sim), layout_strain);
  extend_layout();
}

SnapshotPlan OnlineAnalysis::window_plan(double window_strain) const {
  const SceneConfig& c = scene_.config;
  const double frame_interval =
      c.output.frame_interval && *c.output.frame_interval > 0 ? *c.output.frame_interval : 0.0;
  return plan_window_snapshots(layout_strain_, window_strain, frame_interval, c.analysis.snapshots,
                               static_cast<std::uint64_t>(c.run.seed));
}

void OnlineAnalysis::extend_layout() {
  if (window_strain_ == layout_strain_) return;
  if (msd_) msd_->extend_window(window_strain_ / layout_strain_);
  const SceneConfig& c = scene_.config;
  if (vortices_) {
    const PairCorrelationOptions& o = vortices_->pair_correlation.options();
    const auto snapshots = static_cast<std::int64_t>(window_plan(window_strain_).strains.size());
    vortices_->pair_correlation.extend_blocks(
        blocks_for(snapshots, o.expected_snapshots, o.blocks));
  }
  if (tracks_) {
    const VortexTrackOptions& o = tracks_->tracker.options();
    tracks_->tracker.extend_blocks(blocks_for(
        tracking_frames(window_strain_, c.analysis.track_interval), o.expected_frames, o.blocks));
  }
}

void OnlineAnalysis::start(const Simulation& sim) {
  start_step_ = sim.step;
  start_strain_ = sim.strain;
  next_snapshot_ = 0;
  next_track_frame_ = 0;
  const SnapshotPlan plan = window_plan(window_strain_);
  snapshot_strains_ = plan.strains;
  snapshot_frames_ = plan.frames;
}

void OnlineAnalysis::extend_to(double window_strain) {
  if (!(window_strain > window_strain_)) return;
  window_strain_ = window_strain;
  extend_layout();
  // The snapshots taken stay as they were; then the lengthened plan's others, in its order.
  const auto taken = static_cast<std::size_t>(next_snapshot_);
  std::vector<double> strains(snapshot_strains_.begin(), snapshot_strains_.begin() + taken);
  std::vector<std::int64_t> frames(snapshot_frames_.begin(), snapshot_frames_.begin() + taken);
  const SnapshotPlan plan = window_plan(window_strain_);
  for (std::size_t k = 0; k < plan.strains.size(); ++k) {
    bool was_taken = false;
    for (std::size_t t = 0; t < taken && !was_taken; ++t)
      was_taken = strains[t] == plan.strains[k] && frames[t] == plan.frames[k];
    if (was_taken) continue;
    strains.push_back(plan.strains[k]);
    frames.push_back(plan.frames[k]);
  }
  snapshot_strains_ = std::move(strains);
  snapshot_frames_ = std::move(frames);
}

void OnlineAnalysis::gather_by_id(const Simulation& sim) {
  const Grains& g = sim.grains;
  sim.full_step_velocities(fvx_, fvy_, fw_);
  gather_in_id_order(g, g.x, x_);
  gather_in_id_order(g, g.y, y_);
  gather_in_id_order(g, fvx_, vx_);
  gather_in_id_order(g, fvy_, vy_);
}

bool OnlineAnalysis::parallel_work_due(const Simulation& sim) const {
  // The conditions of after_step's three parts, in its order.
  if (msd_ && (sim.step - start_step_) % scene_.msd_steps == 0) return true;
  if (tracks_ && sim.strain >= start_strain_ + static_cast<double>(next_track_frame_) *
                                                   tracks_->tracker.options().interval)
    return true;
  return vortices_ && next_snapshot_ < static_cast<std::int64_t>(snapshot_strains_.size()) &&
         sim.strain >= start_strain_ + snapshot_strains_[next_snapshot_];
}

void OnlineAnalysis::after_step(const Simulation& sim) {
  const std::int64_t since = sim.step - start_step_;
  if (msd_ && since % scene_.msd_steps == 0) {
    const Grains& g = sim.grains;
    gather_in_id_order(g, g.displacement_y, dy_);
    const double interval = msd_->options().sample_interval;
    const std::int64_t sample = since / scene_.msd_steps;  // exact: since is a multiple
    msd_->add_sample(static_cast<double>(sample) * interval, dy_);
  }
  take_snapshots(sim);
}

void OnlineAnalysis::take_due_snapshots(const Simulation& sim) {
  take_snapshots(sim);
}

void OnlineAnalysis::take_snapshots(const Simulation& sim) {
  bool gathered = false;
  if (tracks_) {
    const double interval = tracks_->tracker.options().interval;
    while (sim.strain >= start_strain_ + static_cast<double>(next_track_frame_) * interval) {
      if (!gathered) {
        gather_by_id(sim);
        gather_in_id_order(sim.grains, sim.grains.displacement_y, dy_);
      }
      gathered = true;
      tracks_->add(x_, y_, vx_, vy_, dy_, sim.box);
      ++next_track_frame_;
    }
  }
  if (!vortices_) return;
  // The driver writes a frame at the first step whose strain reaches the frame strain; the same
  // rule here makes a snapshot coincide with its frame.
  while (next_snapshot_ < static_cast<std::int64_t>(snapshot_strains_.size()) &&
         sim.strain >= start_strain_ + snapshot_strains_[next_snapshot_]) {
    if (!gathered) gather_by_id(sim);
    gathered = true;
    vortices_->add(x_, y_, vx_, vy_, sim.box, sim.step, snapshot_frames_[next_snapshot_]);
    ++next_snapshot_;
  }
}

void OnlineAnalysis::report(io::SummaryJson& summary, io::H5mdWriter& writer) const {
  std::optional<MsdResult> msd;
  if (msd_) msd = msd_->result();
  report_analysis(msd, vortices_.get(), scene_.shear_rate, scene_.units, summary, &writer);
  if (tracks_) report_tracks(*tracks_, scene_.shear_rate, scene_.units, summary, &writer);
}

void report_tracks(const VortexTrackAnalysis& tracks, double shear_rate, const UserUnits& units,
                   io::SummaryJson& summary, io::H5mdWriter* writer) {
  const VortexTracker& tracker = tracks.tracker;
  const VortexTrackResult r = tracker.result();
  const double per_strain = r.strain_covered > 0 ? 1.0 / r.strain_covered : NAN;
  summary.set("vortex_track_interval", tracker.options().interval);
  summary.set("vortex_track_overlap", tracker.options().overlap);
  summary.set("vortex_track_frames", r.frames);
  summary.set("vortex_tracks", r.tracks);
  summary.set("vortex_lifetime_estimator", std::string("kaplan_meier_mean_restricted_to_longest"));
  summary.set("vortex_lifetime", r.lifetime);  // strain
  summary.set("vortex_lifetime_err", r.lifetime_err);
  summary.set("vortex_lifetime_ti", r.lifetime / shear_rate);  // t_i
  summary.set("vortex_lifetime_ti_err", r.lifetime_err / shear_rate);
  summary.set("vortex_lifetime_completed", r.completed_lifetime);
  summary.set("vortex_lifetime_completed_err", r.completed_lifetime_err);
  summary.set("vortex_lifetime_tracks", r.lifetime_tracks);
  summary.set("vortex_lifetime_censored_fraction", r.censored_fraction);
  summary.set("vortex_births_per_strain", static_cast<double>(r.births) * per_strain);
  summary.set("vortex_deaths_per_strain", static_cast<double>(r.deaths) * per_strain);
  summary.set("vortex_merges_per_strain", static_cast<double>(r.merges) * per_strain);
  summary.set("vortex_splits_per_strain", static_cast<double>(r.splits) * per_strain);
  summary.set("vortex_rotation_over_shear_rate", r.rotation_rate / shear_rate);
  summary.set("vortex_rotation_over_shear_rate_err", r.rotation_rate_err / shear_rate);
  summary.set("vortex_drift_over_d_shear_rate", r.drift_speed / shear_rate);
  summary.set("vortex_drift_over_d_shear_rate_err", r.drift_speed_err / shear_rate);
  summary.set("vortex_step", r.step_rms);  // s / d
  summary.set("vortex_step_err", r.step_rms_err);
  summary.set("vortex_step_count", r.steps);
  if (!writer) return;
  std::vector<double> rows = tracker.observations();
  const std::size_t columns = VortexTracker::kObservationColumns;
  const std::size_t observations = rows.size() / columns;
  for (std::size_t k = 0; k < observations; ++k) {
    double* row = rows.data() + k * columns;
    row[3] *= units.length;
    row[4] *= units.length;
    row[5] *= units.velocity();
    row[6] *= units.velocity();
    row[7] /= units.time;
  }
  if (observations > 0) {
    writer->write_analysis_array(
        "vortex_tracks/observations", rows, {observations, columns},
        {{"columns", std::string("track, frame, grains, centre_x, centre_y, drift_vx, drift_vy, "
                                 "rotation_rate")},
         {"definition",
          std::string("per vortex and tracking frame (every track_interval strain from the "
                      "start of the window): its track, its size, its centre of mass, the "
                      "centre's velocity minus the mean flow there, and its least-squares rigid "
                      "rotation rate about the centre (counter-clockwise positive; the mean "
                      "flow's is -gamma_dot / 2); user units")},
         {"track_interval_strain", tracker.options().interval}});
  }
  const std::vector<std::int64_t> table = tracker.track_table();
  if (!table.empty()) {
    writer->write_analysis_integers(
        "vortex_tracks/tracks", table, {table.size() / 4, 4},
        {{"columns", std::string("first_frame, last_frame, present_in_first_frame, "
                                 "alive_in_last_frame")}});
  }
  std::vector<double> steps = tracker.steps();
  for (double& v : steps) v *= units.length;
  if (!steps.empty()) {
    writer->write_analysis_array(
        "vortex_tracks/steps", steps, {steps.size()},
        {{"definition", std::string("per completed stay of a grain in one vortex track: its own "
                                    "y displacement from the first frame of the stay to the "
                                    "last; user length")}});
  }
}

namespace {

void write_msd_arrays(const MsdResult& msd, const UserUnits& units, io::H5mdWriter& writer) {
  std::vector<double> lag(msd.lag_time.size()), value(msd.msd.size());
  for (std::size_t k = 0; k < lag.size(); ++k) {
    lag[k] = msd.lag_time[k] * units.time;
    value[k] = msd.msd[k] * units.length * units.length;
  }
  writer.write_analysis_array("msd/lag_time", lag, {lag.size()},
                              {{"unit", unit_string(units, 0, 1, 0)}});
  writer.write_analysis_array(
      "msd/value", value, {value.size()},
      {{"unit", unit_string(units, 2, 0, 0)},
       {"definition", std::string("<(dy - <dy>)^2> over grains and time origins, own y motion, "
                                  "centre-of-mass displacement removed")},
       {"diffusivity_t_i_over_d2", msd.diffusivity},
       {"fit", std::string("least squares msd = 2 D t + c over t gamma_dot > fit_from")}});
}

void write_vortex_arrays(const VortexAnalysis& vortices, const PairCorrelationResult& g,
                         const UserUnits& units, io::H5mdWriter& writer) {
  std::vector<double> r(g.bin_centre), same(g.same_pairs.begin(), g.same_pairs.end());
  for (double& v : r) v *= units.length;
  io::AnalysisAttributes a{
      {"self_pairs",
       std::string(vortices.pair_correlation.options().self_pairs ? "counted" : "left out")},
      {"self_g", g.self_g},
      {"vortex_size_over_d", g.vortex_size},
      {"definition", std::string("g(r): probability that two grains at distance r are in "
                                 "the same vortex; l = sum (r + d) g / sum g")}};
  io::AnalysisAttributes r_attributes = a;
  r_attributes["unit"] = unit_string(units, 1, 0, 0);
  writer.write_analysis_array("pair_correlation/r", r, {r.size()}, r_attributes);
  writer.write_analysis_array("pair_correlation/g", g.g, {g.g.size()}, a);
  writer.write_analysis_array(
      "pair_correlation/all_pairs", g.all_pairs_per_window, {g.all_pairs_per_window.size()},
      {{"definition", std::string("all pairs per bin over the window's snapshots: near bins "
                                  "counted; beyond, the homogeneous count of each snapshot's "
                                  "cell, or (reference_snapshots > 0) the pairs counted in "
                                  "the reference snapshots times snapshots / "
                                  "reference_snapshots")},
       {"reference_snapshots", static_cast<double>(g.reference_snapshots)}});
  writer.write_analysis_array("pair_correlation/same_vortex_pairs", same, {same.size()});
  const auto h = vortices.statistics.size_histogram();
  std::vector<double> hist(std::max<std::size_t>(h.size(), 1), 0.0);  // one entry at least
  std::copy(h.begin(), h.end(), hist.begin());
  writer.write_analysis_array(
      "vortices/size_histogram", hist, {hist.size()},
      {{"definition", std::string("entry s: vortices of s grains, summed over snapshots")}});
  const std::size_t snapshots = vortices.label_steps.size();
  if (snapshots == 0) return;
  const std::size_t grains = vortices.labels.size() / snapshots;
  writer.write_analysis_integers(
      "vortices/labels", vortices.labels, {snapshots, grains},
      {{"definition",
        std::string("per snapshot (row) and grain in id order: the label of the largest vortex "
                    "holding the grain (0 the largest, by size then grain list), -1 outside "
                    "any vortex")}});
  writer.write_analysis_integers("vortices/label_steps", vortices.label_steps, {snapshots},
                                 {{"definition", std::string("step of each snapshot")}});
  writer.write_analysis_integers(
      "vortices/label_frames", vortices.label_frames, {snapshots},
      {{"definition",
        std::string("index of each snapshot among /particles/grains frames, -1 if none")}});
}

}  // namespace

void report_analysis(const std::optional<MsdResult>& msd, const VortexAnalysis* vortices,
                     double shear_rate, const UserUnits& units, io::SummaryJson& summary,
                     io::H5mdWriter* writer) {
  double d = NAN, d_err = NAN;
  if (msd) {
    d = msd->diffusivity;
    d_err = msd->diffusivity_err;
    summary.set("diffusivity", d);  // D t_i / d^2
    summary.set("diffusivity_err", d_err);
    summary.set("diffusivity_over_d2_gammadot", d / shear_rate);
    summary.set("diffusivity_over_d2_gammadot_err", d_err / shear_rate);
    summary.set("diffusivity_through_origin", msd->diffusivity_through_origin);
    summary.set("msd_fit_from_strain", msd->fit_from_time * shear_rate);
    summary.set("msd_fit_until_strain", msd->fit_until_time * shear_rate);
    summary.set("msd_crossover_strain", msd->crossover_strain);
    summary.set("msd_crossover", msd->crossover_msd);
    if (writer) write_msd_arrays(*msd, units, *writer);
  }
  if (!vortices) return;
  const PairCorrelationResult g = vortices->pair_correlation.result();
  const PairCorrelationOptions& o = vortices->pair_correlation.options();
  const double l = g.vortex_size, l_err = g.vortex_size_err;
  summary.set("vortex_size", l);
  summary.set("vortex_size_err", l_err);
  summary.set("vortex_self_pairs", o.self_pairs);
  summary.set("vortex_jamming_threshold",
              std::string(vortices->touching() ? "touching" : "all_edges"));
  summary.set("vortex_pair_weight",
              std::string(o.weight == PairWeight::Count ? "count" : "probability"));
  summary.set("vortex_pair_distance",
              std::string(o.distance == PairDistance::Contact ? "contact" : "centres"));
  summary.set("vortex_snapshots", vortices->statistics.snapshots());
  summary.set("vortex_reference_snapshots", g.reference_snapshots);
  summary.set("vortex_count", vortices->statistics.mean_vortex_count());
  summary.set("vortex_fraction_of_grains", vortices->statistics.mean_fraction_in_vortices());
  summary.set("vortex_mean_grains", vortices->statistics.mean_vortex_size());
  if (msd) {
    const double ratio = d / l;
    summary.set("diffusivity_over_dl_ti", ratio);
    summary.set("diffusivity_over_dl_ti_err", std::fabs(ratio) * std::hypot(d_err / d, l_err / l));
  }
  if (writer) write_vortex_arrays(*vortices, g, units, *writer);
}

}  // namespace shearcell
