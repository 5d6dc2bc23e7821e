#include "src/engine/summary_writer.h"

#include <algorithm>
#include <cmath>

#include "src/engine/run_warnings.h"
#include "src/io/summary_json.h"

namespace shearcell {

SummaryWriter::SummaryWriter(const RunContext& run) {
  const std::int64_t blocks = measure_block_count(run.window_layout_strain);
  for (auto* b : measure_blocks()) *b = BlockAccumulator(static_cast<std::size_t>(blocks));
}

void SummaryWriter::extend(const RunContext& run) {
  const auto blocks =
      extended_block_count(run.window_layout_strain, run.scene.config.run.measure_strain);
  if (blocks)
    for (auto* b : measure_blocks()) b->extend(static_cast<std::size_t>(*blocks));
}

void SummaryWriter::on_sample(const Sample& s, const RunContext& run, const PhaseControl& phases) {
  if (phases.phase() != Phase::Measure) return;
  measure_sums_.add(s);
  // Blocks of the laid-out width: progress through the window as laid out, times its blocks; a
  // lengthened window's later blocks continue the count (limit > 1).
  const double progress = (s.strain - phases.measure_start_strain()) / run.window_layout_strain;
  const auto laid_out = static_cast<double>(measure_block_count(run.window_layout_strain));
  const double limit = static_cast<double>(block_stress_yy_.blocks()) / laid_out;
  const std::size_t b = static_cast<std::size_t>(std::clamp(progress, 0.0, limit) * laid_out);
  block_stress_xy_.add(b, s.stress_xy);
  block_stress_yy_.add(b, s.stress_yy);
  block_packing_.add(b, s.packing_fraction);
  block_coordination_.add(b, s.coordination);
  block_fluctuation_sq_.add(b, s.velocity_fluctuation * s.velocity_fluctuation);
  block_kinetic_.add(b, s.kinetic_energy);
}

void SummaryWriter::write_statistics(io::SummaryJson& j, const RunContext& run) const {
  const SceneConfig& c = run.scene.config;
  j.set("grains", static_cast<std::int64_t>(run.sim.grains.size()));
  j.set("inertial_number_target", c.flow.pressure_control ? c.flow.inertial_number : NAN);
  const auto [syy, syy_err] = block_stress_yy_.mean_and_error();
  // I from the measured sigma_yy: gamma_dot d sqrt(rho / sigma_yy), in units where P = 1.
  const double gd = run.scene.shear_rate;
  const auto [inertial, inertial_err] = BlockAccumulator::mean_and_error(
      {&block_stress_yy_}, [&](const std::vector<double>& m) { return gd / std::sqrt(m[0]); });
  j.set("inertial_number", inertial);
  j.set("inertial_number_err", inertial_err);
  j.set("pressure_ratio", syy);
  j.set("pressure_ratio_err", syy_err);
  // Compression-positive stress: a flow with v_x growing with y carries sigma_xy < 0, so the
  // effective friction is -sigma_xy / sigma_yy.
  const auto [mu, mu_err] =
      BlockAccumulator::mean_and_error({&block_stress_xy_, &block_stress_yy_},
                                       [](const std::vector<double>& m) { return -m[0] / m[1]; });
  j.set("effective_friction", mu);
  j.set("effective_friction_err", mu_err);
  const auto [phi, phi_err] = block_packing_.mean_and_error();
  j.set("packing_fraction", phi);
  j.set("packing_fraction_err", phi_err);
  const auto [z, z_err] = block_coordination_.mean_and_error();
  j.set("coordination", z);
  j.set("coordination_err", z_err);
  j.set("cell_height",
        measure_sums_.count > 0 ? measure_sums_.height / measure_sums_.count : run.sim.box.height);
  j.set("cell_length", run.sim.box.length);
  j.set("measure_layout_strain", run.window_layout_strain);
  j.set("measure_blocks", static_cast<std::int64_t>(block_stress_yy_.blocks()));
  j.set("measure_block_strain", run.window_layout_strain / static_cast<double>(measure_block_count(
                                                               run.window_layout_strain)));
}

io::SummaryJson SummaryWriter::write(const RunContext& run, const PhaseControl& phases,
                                     const ProgressMeter& progress, OutputRecorder& recorder,
                                     AnalysisOperation& analyses) {
  const SceneConfig& c = run.scene.config;
  const Simulation& sim = run.sim;
  io::SummaryJson j;
  write_statistics(j, run);
  j.set("strain_steady", phases.steady_strain());
  // How the transient ended: "fixed" (run.steady_strain), "detected" (the rule of
  // steady_state.h held) or "cap" (run.steady_strain_max reached first).
  j.set("steady_detected", !c.run.steady_strain && phases.steady_detected());
  j.set("steady_end", std::string(c.run.steady_strain        ? "fixed"
                                  : phases.steady_detected() ? "detected"
                                                             : "cap"));
  // Where MSER put the end of the transient (the measurement starts later, at strain_steady).
  j.set("steady_truncation_strain",
        c.run.steady_strain ? NAN : phases.detector().truncation_strain());
  const double wall = progress.wall_seconds(), measure_wall = progress.measure_wall_seconds();
  j.set("transient_wall_fraction", wall > 0 ? 1.0 - measure_wall / wall : NAN);
  j.set("strain_measured", sim.strain - phases.measure_start_strain());
  j.set("steps", sim.step);
  j.set("wall_seconds", wall);
  const double n = static_cast<double>(sim.grains.size());
  j.set("particle_steps_per_second",
        measure_wall > 0 ? n * static_cast<double>(progress.measure_steps()) / measure_wall : NAN);
  j.set("threads", static_cast<std::int64_t>(run.threads));
  j.set("timestep", sim.parameters().dt);
  j.set("shear_rate", run.scene.shear_rate);
  const double gd = run.scene.shear_rate;
  const auto [dv2, dv2_err] = BlockAccumulator::mean_and_error(
      {&block_fluctuation_sq_}, [&](const std::vector<double>& m) { return std::sqrt(m[0]) / gd; });
  j.set("velocity_fluctuation", dv2);
  j.set("velocity_fluctuation_err", dv2_err);
  j.set("list_builds", sim.list.builds);
  j.set("boundary_crossings", sim.crossings);
  if (analyses.active()) {
    recorder.flush();
    auto writer = recorder.open_run_file();
    analyses.report(j, *writer);
    writer->close();
    // What the analyses cost: their share of the measured window's wall time.
    j.set("analysis_wall_seconds", analyses.wall_seconds());
    j.set("analysis_cost_fraction", analyses.wall_seconds() / measure_wall);
  }
  j.set("warnings", run_warnings(j, c));
  j.write_atomically(run.options.out_dir / "summary.json");
  return j;
}

}  // namespace shearcell
