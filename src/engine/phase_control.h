#pragma once
// The phases of a run: prepare (random placement, isotropic compression to P or to the target
// packing, until the settle rule holds) -> steady (shear until `run.steady_strain`, or until the
// SteadyStateDetector judges the flow steady, capped at `run.steady_strain_max`) -> measure
// (`run.measure_strain`) -> done. Runs after every step; the steady blocks close at their strains.
#include <cstdint>

#include "src/engine/run_context.h"
#include "src/engine/state_archive.h"
#include "src/engine/steady_state.h"
#include "src/engine/trigger.h"

namespace shearcell {

/// The preparation's numbers, in one place (times in t_i).
struct PhaseThresholds {
  double initial_packing = 0.4;         ///< packing of the random placement
  double prepare_velocity_decay = 1.0;  ///< viscous damping time while preparing
  double pressure_tolerance = 0.02;     ///< pressure control: settled within this of P ...
  double pressure_hold = 5.0;           ///< ... for this long
  double prepare_time_cap = 2000.0;  ///< pressure control: the preparation ends here at the latest
  double packing_tolerance = 1e-12;  ///< constant volume: the target packing reached to this ...
  double packing_hold = 2.0;         ///< ... for this long
};

/// The settle rule: true once `holds` has been true without a break for longer than `hold`;
/// `since` is the time since which it has (< 0: it does not hold).
bool held_for(bool holds, double time, double hold, double& since);

class PhaseControl {
 public:
  enum class Event { None, ShearStarted, MeasureStarted };

  explicit PhaseControl(PhaseThresholds thresholds = {}) : thresholds_(thresholds) {}
  /// Draws and places the grains of a fresh run and starts the preparation.
  void start_prepare(RunContext& run);
  /// After every step: the transitions out of the preparation and out of the transient.
  Event after_step(RunContext& run);
  /// After a step of the measured window (not the one that opened it), once its duties are done.
  void end_measure_if_done(const RunContext& run);
  /// A finished run whose window was lengthened on resume measures again (done -> measure); the
  /// window's start stays, its end follows run.measure_strain.
  void reopen_window() {
    if (phase_ == Phase::Done) phase_ = Phase::Measure;
  }
  /// Every stress sample (the detector's blocks, during the transient).
  void on_sample(const Sample& s) {
    if (phase_ == Phase::Steady) steady_.add(s.packing_fraction, s.stress_xy, s.stress_yy);
  }

  Phase phase() const { return phase_; }
  bool done() const { return phase_ == Phase::Done; }
  const PhaseThresholds& thresholds() const { return thresholds_; }
  const SteadyStateDetector& detector() const { return steady_; }
  bool steady_detected() const { return steady_detected_; }
  double steady_strain() const { return steady_strain_; }
  double measure_start_strain() const { return measure_start_strain_; }
  /// When the measured window ends.
  Trigger measure_end(const RunContext& run) const {
    return Trigger::at_strain(measure_start_strain_ + run.scene.config.run.measure_strain);
  }

  /// The phase a checkpoint holds, read before the rest is loaded.
  static Phase checkpointed_phase(LoadingArchive& a) {
    Phase p = Phase::Prepare;
    a.integer("driver/phase", p);
    return p;
  }

  template <class A>
  void visit(A& a) {
    a.integer("driver/phase", phase_);
    a.real("driver/settled_since", settled_since_);
    steady_.visit(a, "driver/steady/");
    std::int64_t detected = steady_detected_;
    a.integer("driver/steady_detected", detected);
    steady_detected_ = detected != 0;
    a.real("driver/steady_strain", steady_strain_);
    a.real("driver/measure_start_strain", measure_start_strain_);
    a.real("driver/measure_start_time", measure_start_time_);
    a.integer("driver/measure_start_step", measure_start_step_);
  }

 private:
  bool prepared(const RunContext& run);
  void start_shear(RunContext& run);
  bool transient_over(const RunContext& run);
  void start_measure(const RunContext& run);

  PhaseThresholds thresholds_;
  Phase phase_ = Phase::Prepare;
  double settled_since_ = -1;  ///< time since which the settle rule has held
  SteadyStateDetector steady_;
  bool steady_detected_ = false;
  double steady_strain_ = 0;
  double measure_start_strain_ = 0, measure_start_time_ = 0;
  std::int64_t measure_start_step_ = 0;
};

}  // namespace shearcell
