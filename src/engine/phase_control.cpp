#include "src/engine/phase_control.h"

#include <cmath>
#include <numbers>
#include <vector>

#include "src/engine/scene_builder.h"

namespace shearcell {

bool held_for(bool holds, double time, double hold, double& since) {
  if (!holds)
    since = -1;
  else if (since < 0)
    since = time;
  return since >= 0 && time - since > hold;
}

void PhaseControl::start_prepare(RunContext& run) {
  const Scene& scene = run.scene;
  const SceneConfig& c = scene.config;
  Simulation& sim = run.sim;
  run.rng.seed(static_cast<std::uint64_t>(c.run.seed));
  const std::vector<double> diameters =
      draw_diameters(scene.grain_count, c.grains.polydispersity, run.rng);
  make_grains(sim.grains, diameters, scene.simulation.friction);
  // Random placement at a low packing in a cell of the target's shape, then compression.
  double area = 0;
  for (double d : diameters) area += std::numbers::pi * d * d / 4.0;
  const double scale =
      std::sqrt(area / thresholds_.initial_packing / (scene.length * scene.height));
  sim.box = {scene.length * scale, scene.height * scale, 0.0, 0.0};
  place_randomly(sim.grains, sim.box.length, sim.box.height, run.rng);
  sim.set_parameters(scene.simulation);
  sim.control =
      c.flow.pressure_control ? CellControl::IsotropicPressure : CellControl::IsotropicCompression;
  sim.velocity_decay_time =
      thresholds_.prepare_velocity_decay;  // the grains settle instead of rattling
  sim.prime();
  phase_ = Phase::Prepare;
}

PhaseControl::Event PhaseControl::after_step(RunContext& run) {
  if (phase_ == Phase::Prepare && prepared(run)) {
    start_shear(run);
    return Event::ShearStarted;
  }
  if (phase_ == Phase::Steady && transient_over(run)) {
    start_measure(run);
    return Event::MeasureStarted;
  }
  return Event::None;
}

bool PhaseControl::prepared(const RunContext& run) {
  const Simulation& sim = run.sim;
  const PhaseThresholds& t = thresholds_;
  if (run.scene.config.flow.pressure_control) {
    // Settled: the pressure has stayed within 2 % of P for 5 t_i (or the cap was reached).
    const bool near = std::fabs(sim.filtered_pressure - 1.0) < t.pressure_tolerance;
    return held_for(near, sim.time, t.pressure_hold, settled_since_) ||
           sim.time > t.prepare_time_cap;
  }
  const bool reached =
      sim.packing_fraction() >= *run.scene.config.flow.packing_fraction * (1 - t.packing_tolerance);
  return held_for(reached, sim.time, t.packing_hold, settled_since_);
}

void PhaseControl::start_shear(RunContext& run) {
  const Scene& scene = run.scene;
  Simulation& sim = run.sim;
  sim.box.shear_rate = scene.shear_rate;
  sim.control = scene.config.flow.pressure_control ? CellControl::NormalStress : CellControl::Fixed;
  sim.velocity_decay_time = 0;
  sim.strain = 0;
  // A linear velocity profile, with the rotation of the affine flow.
  sim.sync_velocity_estimates();
  Grains& g = sim.grains;
  for (std::size_t k = 0; k < g.size(); ++k) {
    g.vx[k] = g.vx_est[k] = streaming_velocity(sim.box, g.y[k]);
    g.vy[k] = g.vy_est[k] = 0.0;
    if (g.rotates()) g.omega[k] = g.omega_est[k] = -0.5 * scene.shear_rate;
  }
  sim.filtered_stress_yy = sim.filtered_pressure;
  sim.recompute_forces();
  phase_ = Phase::Steady;
  steady_ = SteadyStateDetector();
}

bool PhaseControl::transient_over(const RunContext& run) {
  const RunConfig& c = run.scene.config.run;
  const Moment now{run.sim.step, run.sim.strain, 0};
  if (c.steady_strain) return Trigger::at_strain(*c.steady_strain).due(now);
  // Auto: the statistical rule of steady_state.h, judged at the end of every block.
  if (!Trigger::at_strain(steady_.next_block_end()).due(now)) return false;
  const bool steady = steady_.close_block();
  if (steady) steady_detected_ = true;
  return steady || Trigger::at_strain(c.steady_strain_max).due(now);
}

void PhaseControl::start_measure(const RunContext& run) {
  phase_ = Phase::Measure;
  steady_strain_ = run.sim.strain;
  measure_start_strain_ = run.sim.strain;
  measure_start_time_ = run.sim.time;
  measure_start_step_ = run.sim.step;
}

void PhaseControl::end_measure_if_done(const RunContext& run) {
  if (phase_ == Phase::Measure && measure_end(run).due({run.sim.step, run.sim.strain, 0}))
    phase_ = Phase::Done;
}

}  // namespace shearcell
