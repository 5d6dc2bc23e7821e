#include "src/engine/progress_meter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace shearcell {
std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return std::string("-");
  const auto total = static_cast<long long>(std::ceil(seconds));
  const long long h = total / 3600, m = total / 60 % 60, sec = total % 60;
  char b[64];
  if (h > 0)
    std::snprintf(b, sizeof b, "%lldh%02lldm%02llds", h, m, sec);
  else if (m > 0)
    std::snprintf(b, sizeof b, "%lldm%02llds", m, sec);
  else
    std::snprintf(b, sizeof b, "%llds", sec);
  return std::string(b);
}

std::string ProgressMeter::line(const RunContext& run, const PhaseControl& phases,
                                double particle_steps_per_second) const {
  const Simulation& sim = run.sim;
  const SceneConfig& c = run.scene.config;
  const double grains = static_cast<double>(sim.grains.size());
  const double strain_per_second =
      particle_steps_per_second / grains * sim.parameters().dt * run.scene.shear_rate;
  const double measure = c.run.measure_strain;
  char where[160];
  std::string eta;
  const Phase phase = phases.phase();
  switch (phase) {
    case Phase::Prepare: {
      // The compression's length is not known ahead; the shear after it is.
      const double shear =
          (c.run.steady_strain ? *c.run.steady_strain : c.run.steady_strain_max) + measure;
      std::snprintf(where, sizeof where, "t = %.4g t_i, compressing to %s", sim.time,
                    c.flow.pressure_control ? "P" : "the target packing");
      eta = "run: this phase, then " + std::string(c.run.steady_strain ? "" : "at most ") +
            format_duration(shear / strain_per_second);
      break;
    }
    case Phase::Steady: {
      const double end = c.run.steady_strain ? *c.run.steady_strain : c.run.steady_strain_max;
      std::snprintf(where, sizeof where, "strain %.3f / %.4g (%s)", sim.strain, end,
                    c.run.steady_strain ? "fixed" : "cap of auto detection");
      eta = "run " + std::string(c.run.steady_strain ? "" : "at most ") +
            format_duration((end - sim.strain + measure) / strain_per_second);
      break;
    }
    case Phase::Measure: {
      const double window = sim.strain - phases.measure_start_strain();
      std::snprintf(where, sizeof where, "window strain %.3f / %.4g", window, measure);
      eta = "run " + format_duration((measure - window) / strain_per_second);
      break;
    }
    case Phase::Done:
      std::snprintf(where, sizeof where, "window strain %.3f / %.4g",
                    sim.strain - phases.measure_start_strain(), measure);
      eta = "done";
      break;
  }
  char rate[32] = "-";  // no step since the last line (a resumed run that was done)
  if (particle_steps_per_second > 0)
    std::snprintf(rate, sizeof rate, "%.3g", particle_steps_per_second);
  char b[400];
  std::snprintf(b, sizeof b, "[%s] %s  sigma_yy/P %.3f  phi %.4f  %s particle-steps/s  ETA %s",
                phase_name(phase), where,
                phase == Phase::Prepare ? sim.filtered_pressure : sim.filtered_stress_yy,
                sim.packing_fraction(), rate, eta.c_str());
  return std::string(b);
}

void ProgressMeter::account(const Moment& now, Phase before) {
  const double dt = now.wall_seconds - wall_mark_;
  wall_seconds_ += dt;
  wall_mark_ = now.wall_seconds;
  if (before == Phase::Measure) measure_wall_seconds_ += dt;
}

void ProgressMeter::print(const RunContext& run, const PhaseControl& phases, const Moment& now,
                          bool force) {
  if (!force && !trigger_.due(now)) return;
  const double since = now.wall_seconds - trigger_.wall_mark();
  const double rate = static_cast<double>(now.step - trigger_.step_mark()) *
                      static_cast<double>(run.sim.grains.size()) / std::max(since, 1e-9);
  trigger_.mark(now);
  if (run.options.quiet) return;
  const Phase phase = phases.phase();
  const std::string text = line(run, phases, rate);
  if (terminal_) {
    // One line per phase, rewritten in place; a new phase (or the end) keeps the last one.
    if (printed_phase_ >= 0 && printed_phase_ != static_cast<int>(phase)) std::fputc('\n', stderr);
    std::fprintf(stderr, "\r%s\033[K", text.c_str());
    if (phase == Phase::Done) std::fputc('\n', stderr);
    std::fflush(stderr);
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  printed_phase_ = static_cast<int>(phase);
}

}  // namespace shearcell
