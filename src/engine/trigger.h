#pragma once
// When an operation of a run acts, after HOOMD-blue's triggers: on one of the run's three clocks,
// the step, the strain and the wall clock. The driver asks each operation's trigger at a moment;
// a trigger that fires moves its own mark (the step or wall time of the firing), so "every n
// steps since the last row" and "every ten wall-clock minutes" need no bookkeeping outside.
#include <cstdint>
#include <string>

namespace shearcell {

/// Where a run stands: its step, its strain, and the wall time (seconds since the process began
/// it).
struct Moment {
  std::int64_t step = 0;
  double strain = 0;
  double wall_seconds = 0;
};

class Trigger {
 public:
  enum class Kind { Never, Periodic, AfterSteps, AtStrain, EverySeconds };

  /// At every step that is a multiple of `period` (HOOMD's PeriodicTrigger).
  static Trigger periodic(std::int64_t period) { return Trigger(Kind::Periodic, period, 0); }
  /// Once `steps` steps have passed since the last firing (the mark; 0 at first).
  static Trigger after_steps(std::int64_t steps) { return Trigger(Kind::AfterSteps, steps, 0); }
  /// Whenever the strain has reached `strain` (the owner moves it on with set_strain).
  static Trigger at_strain(double strain) { return Trigger(Kind::AtStrain, 0, strain); }
  /// Once `seconds` of wall time have passed since the last firing (or since start()).
  static Trigger every_seconds(double seconds) { return Trigger(Kind::EverySeconds, 0, seconds); }
  static Trigger every_minutes(double minutes) { return every_seconds(minutes * 60.0); }
  static Trigger never() { return Trigger(Kind::Never, 0, 0); }

  /// True when the trigger is due at `now`; does not move the mark.
  bool due(const Moment& now) const {
    switch (kind_) {
      case Kind::Never:
        return false;
      case Kind::Periodic:
        return now.step % steps_ == 0;
      case Kind::AfterSteps:
        return now.step - step_mark_ >= steps_;
      case Kind::AtStrain:
        return now.strain >= value_;
      case Kind::EverySeconds:
        return now.wall_seconds - wall_mark_ >= value_;
    }
    return false;
  }
  /// due(now), and when due the mark moves to now.
  bool operator()(const Moment& now) {
    if (!due(now)) return false;
    mark(now);
    return true;
  }
  /// Moves the mark to `now` as if the trigger had fired (the start of a process, a forced firing).
  void mark(const Moment& now) {
    step_mark_ = now.step;
    wall_mark_ = now.wall_seconds;
  }
  void set_strain(double strain) { value_ = strain; }

  Kind kind() const { return kind_; }
  std::int64_t step_mark() const { return step_mark_; }
  double wall_mark() const { return wall_mark_; }
  /// The step mark is part of the run's state (checkpoints); the wall mark is not.
  template <class A>
  void visit(A& a, const std::string& name) {
    a.integer(name, step_mark_);
  }

 private:
  Trigger(Kind kind, std::int64_t steps, double value)
      : kind_(kind), steps_(steps), value_(value) {}
  Kind kind_;
  std::int64_t steps_;
  double value_;
  std::int64_t step_mark_ = 0;
  double wall_mark_ = 0;
};

}  // namespace shearcell
