#pragma once
// Progress on stderr every two wall-clock seconds: the phase with its own target (the compression
// time; the shear strain of the transient against its end; the strain within the measured window
// against its length), the stress, packing, particle-steps/s and the ETA of the whole run. On a
// terminal one line per phase, rewritten in place; otherwise one plain line each time. Also the
// run's wall-time accounts (summed over the processes of a resumed run) that the summary
// reports: the whole run's, and the measured window's with its steps.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "src/engine/phase_control.h"
#include "src/engine/run_context.h"
#include "src/engine/trigger.h"

namespace shearcell {

/// A duration for a human: rounded up to whole seconds (a second left shows as 1s, not 0s), with
/// the larger units only when they are non-zero ("2m05s", "1h02m00s"); "-" when not finite.
std::string format_duration(double seconds);

class ProgressMeter {
 public:
  static constexpr double kProgressSeconds = 2.0;

  /// The process starts (or resumes) the run at `now`.
  void start(const Moment& now) {
    wall_mark_ = now.wall_seconds;
    trigger_.mark(now);
  }
  /// After every step, with the phase the step was taken in.
  void count_step(Phase before) {
    if (before == Phase::Measure) ++measure_steps_;
  }
  /// Adds the wall time since the last call (to the measured window's when `before` is Measure).
  void account(const Moment& now, Phase before);
  /// The progress line, when its trigger fires (or `force`); nothing with --quiet.
  void print(const RunContext& run, const PhaseControl& phases, const Moment& now, bool force);
  /// The progress text at `particle_steps_per_second` (no newline).
  std::string line(const RunContext& run, const PhaseControl& phases,
                   double particle_steps_per_second) const;

  const Trigger& trigger() const { return trigger_; }
  double wall_seconds() const { return wall_seconds_; }
  double measure_wall_seconds() const { return measure_wall_seconds_; }
  std::int64_t measure_steps() const { return measure_steps_; }

  template <class A>
  void visit(A& a) {
    a.real("driver/wall_seconds", wall_seconds_);
    a.real("driver/measure_wall_seconds", measure_wall_seconds_);
    a.integer("driver/measure_steps", measure_steps_);
  }

 private:
  Trigger trigger_ = Trigger::every_seconds(kProgressSeconds);
  bool terminal_ = isatty(fileno(stderr)) != 0;
  int printed_phase_ = -1;  ///< the phase of the last line printed, -1 before the first
  double wall_mark_ = 0;
  double wall_seconds_ = 0, measure_wall_seconds_ = 0;
  std::int64_t measure_steps_ = 0;
};

}  // namespace shearcell
