#include "src/engine/progress_meter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace shearcell {
namespace {

std::string format_eta(double seconds) {
  char b[64];
  if (!std::isfinite(seconds) || seconds < 0) return std::string("-");
  std::snprintf(b, sizeof b, "%dh%02dm%02ds", static_cast<int>(seconds / 3600),
                static_cast<int>(seconds / 60) % 60, static_cast<int>(seconds) % 60);
  return std::string(b);
}

}  // namespace

void ProgressMeter::account(const Moment& now, Phase before) {
  const double dt = now.wall_seconds - wall_mark_;
  wall_seconds_ += dt;
  wall_mark_ = now.wall_seconds;
  if (before == Phase::Measure) measure_wall_seconds_ += dt;
}

void ProgressMeter::print(const RunContext& run, const PhaseControl& phases, const Moment& now,
                          bool force) {
  if (!force && !trigger_.due(now)) return;
  const Simulation& sim = run.sim;
  const double since = now.wall_seconds - trigger_.wall_mark();
  const double rate = static_cast<double>(now.step - trigger_.step_mark()) *
                      static_cast<double>(sim.grains.size()) / std::max(since, 1e-9);
  trigger_.mark(now);
  if (run.options.quiet) return;
  const SceneConfig& c = run.scene.config;
  std::string target = "-", eta = "-";
  const double strain_per_second =
      rate / static_cast<double>(sim.grains.size()) * sim.parameters().dt * run.scene.shear_rate;
  double strain_shown = sim.strain;
  const Phase phase = phases.phase();
  if (phase == Phase::Steady) {
    const double end = c.run.steady_strain ? *c.run.steady_strain : c.run.steady_strain_max;
    target = c.run.steady_strain ? std::to_string(end) : "auto";
    eta = format_eta((end - sim.strain + c.run.measure_strain) / strain_per_second) +
          (c.run.steady_strain ? "" : " (at most)");
  } else if (phase == Phase::Measure) {
    strain_shown = sim.strain - phases.measure_start_strain();
    target = std::to_string(c.run.measure_strain);
    eta = format_eta((c.run.measure_strain - strain_shown) / strain_per_second);
  }
  std::fprintf(stderr,
               "[%s] t = %.4g t_i  strain %.3f / %s  sigma_yy/P %.3f  phi %.4f  %.3g "
               "particle-steps/s  ETA %s\n",
               phase_name(phase), sim.time, strain_shown, target.c_str(),
               phase == Phase::Prepare ? sim.filtered_pressure : sim.filtered_stress_yy,
               sim.packing_fraction(), rate, eta.c_str());
}

}  // namespace shearcell
