// The run as a short loop over operations, after HOOMD-blue's System::run: each step the engine
// advances, then each operation acts when its trigger says so. The operations, each with its
// state and its checkpoint fields (visit(archive)):
//   PhaseControl        prepare -> steady -> measure -> done            every step
//   OutputRecorder      observable rows, frames, the pending output     samples' steps / strains
//   AnalysisOperation   the online analyses of the measured window      every step of it
//   ProgressMeter       progress line, ETA, wall-time accounts          every 2 s (wall clock)
//   CheckpointOperation checkpoint.h5, --resume                         every checkpoint_minutes
//   SummaryWriter       the window's statistics, summary.json, warnings when done
// The wall clock is read every 64 steps and at each change of phase.
//
// The steps run inside one hold of the step's threads (ThreadTeam::hold, thread_team.h): the
// passes of every step then start with a handoff, not an OpenMP region. The online analyses open
// OpenMP regions of their own, so at a step where they have work the driver leaves the hold, runs
// them on the same threads and holds them again; checkpoints and progress run inside, on thread 0.
#include "src/engine/run_driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "src/config/config_loader.h"
#include "src/core/errors.h"
#include "src/engine/analysis_operation.h"
#include "src/engine/checkpoint_operation.h"
#include "src/engine/output_recorder.h"
#include "src/engine/phase_control.h"
#include "src/engine/progress_meter.h"
#include "src/engine/run_context.h"
#include "src/engine/run_warnings.h"
#include "src/engine/stop_signal.h"
#include "src/engine/summary_writer.h"
#include "src/engine/thread_team.h"
#include "src/engine/trigger.h"
#include "src/engine/window_lengthening.h"

namespace shearcell {
namespace {

class RunDriver {
 public:
  RunDriver(const SceneConfig& config, const RunOptions& options)
      : run_(config, options),
        recorder_(run_),
        summary_(run_),
        checkpoint_(options.out_dir / "checkpoint.h5", to_toml(run_.scene.config),
                    run_.scene.config.output.checkpoint_minutes) {}

  int execute();

 private:
  Moment moment() const {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return {run_.sim.step, run_.sim.strain, wall};
  }
  void start();
  void resume();
  int finish_run();
  void on_sample(const Sample& s);
  bool after_step();
  void finish_step(Phase before);
  std::optional<int> housekeeping(Phase before, long long steps_here);
  void write_checkpoint();
  template <class A>
  void visit(A& a);

  RunContext run_;
  PhaseControl phases_;
  OutputRecorder recorder_;
  SummaryWriter summary_;
  ProgressMeter progress_;
  AnalysisOperation analyses_;
  CheckpointOperation checkpoint_;
  Trigger wall_clock_check_ = Trigger::periodic(64);
  std::chrono::steady_clock::time_point start_;
};

/// Every checkpoint field, each operation naming its own (the engine's first: the analyses read
/// it).
template <class A>
void RunDriver::visit(A& a) {
  run_.visit(a);
  phases_.visit(a);
  recorder_.visit(a);
  summary_.visit(a);
  progress_.visit(a);
  analyses_.visit(a, run_);
  checkpoint_.visit(a);
}

void RunDriver::start() {
  OutputRecorder::check_directory(run_.options);
  if (run_.options.resume) {
    resume();
  } else {
    phases_.start_prepare(run_);
    recorder_.create_files(run_, checkpoint_.config_text());
  }
  start_ = std::chrono::steady_clock::now();
  const Moment now = moment();
  progress_.start(now);
  checkpoint_.mark(now);
}

/// Loads the checkpoint; a window whose length changed is laid out anew before it began, or
/// lengthened (window_lengthening.h) once it has.
void RunDriver::resume() {
  Phase checkpointed = Phase::Prepare;
  bool window_changed = false;
  checkpoint_.load([&](LoadingArchive& a, const ResumeChanges& changes) {
    checkpointed = PhaseControl::checkpointed_phase(a);
    if (changes.before_window_change && checkpointed >= Phase::Measure)
      throw InputError("--resume: " + *changes.before_window_change +
                       ", but the checkpointed run is past the start of its measured window: "
                       "start a new run with it, or resume with the checkpointed value");
    window_changed = changes.measure_strain_changed || changes.before_window_change;
    // The window as the checkpoint has it; its layout unless the checkpoint stores another.
    run_.window_loaded_strain = changes.checkpointed_measure_strain;
    run_.window_layout_strain = changes.checkpointed_measure_strain;
    run_.prepare_load();
    visit(a);
  });
  run_.check_loaded(checkpoint_.path().string());
  const bool lengthened = window_changed && checkpointed >= Phase::Measure;
  if (lengthened) {
    check_lengthening(run_.window_layout_strain, run_.window_loaded_strain,
                      run_.scene.config.run.measure_strain);
  } else if (checkpointed < Phase::Measure) {
    // Before the window its blocks, lags and snapshots are laid out from the new length.
    run_.window_layout_strain = run_.scene.config.run.measure_strain;
    if (window_changed) summary_ = SummaryWriter(run_);
  }
  recorder_.resume_output(checkpoint_.config_text());
  if (lengthened) {
    // A window lengthened past its old end (or before it): the blocks, analyses and frames
    // run on; what the loaded state is already due (a frame or snapshot at the old end) is
    // taken from it, as the step that reached that strain would have.
    phases_.reopen_window();
    summary_.extend(run_);
    recorder_.after_step(run_, phases_.measure_start_strain());
    analyses_.extend(run_);
  }
}

void RunDriver::on_sample(const Sample& s) {
  recorder_.on_sample(s, phases_.phase());
  phases_.on_sample(s);
  summary_.on_sample(s, run_, phases_);
}

/// The operations after a step up to the online analyses; true when these have work at this step
/// (analyses_.after_step, then finish_step, complete the step).
bool RunDriver::after_step() {
  const PhaseControl::Event event = phases_.after_step(run_);
  if (phases_.phase() != Phase::Measure) return false;
  if (event == PhaseControl::Event::MeasureStarted) analyses_.start(run_);
  recorder_.after_step(run_,
                       phases_.measure_start_strain());  // the window's first frame at strain 0
  return AnalysisOperation::trigger().due({run_.sim.step, run_.sim.strain, 0}) &&
         analyses_.due(run_);
}

/// The operations after the online analyses.
void RunDriver::finish_step(Phase before) {
  if (phases_.phase() == Phase::Measure && before == Phase::Measure)
    phases_.end_measure_if_done(run_);
  progress_.count_step(before);
}

/// Every 64 steps and at a change of phase: the wall clock, the stability check, progress, the
/// stop requests and the checkpoint's trigger. Returns the exit status when the run stops here.
std::optional<int> RunDriver::housekeeping(Phase before, long long steps_here) {
  const Moment now = moment();
  progress_.account(now, before);
  const Simulation& sim = run_.sim;
  if (!std::isfinite(sim.box.height) || !std::isfinite(sim.filtered_stress_yy))
    throw RunError("the simulation became unstable (non-finite cell height or stress) at step " +
                   std::to_string(sim.step));
  progress_.print(run_, phases_, now, false);
  const int sig = requested_stop_signal();
  const long long stop_after = run_.options.stop_after_steps;
  if (sig != 0 || (stop_after >= 0 && steps_here >= stop_after)) {
    write_checkpoint();
    if (!run_.options.quiet)
      std::fprintf(stderr, "stopped at step %lld: checkpoint written; continue with --resume\n",
                   static_cast<long long>(sim.step));
    return sig == SIGTERM ? 143 : (sig != 0 ? 130 : 0);
  }
  if (checkpoint_.due(now)) write_checkpoint();
  return std::nullopt;
}

void RunDriver::write_checkpoint() {
  recorder_.flush();  // the checkpoint records run.h5's row counts after it
  run_.sim.sync_velocity_estimates();
  checkpoint_.write([this](SavingArchive& a) { visit(a); });
  checkpoint_.mark(moment());
}

int RunDriver::execute() {
  start();
  const auto sample_hook = [this](const Sample& s) { on_sample(s); };
  long long steps_here = 0;
  std::optional<int> status;
  Phase before = phases_.phase();
  bool analyses_due = false;
  const auto finish = [&] {
    finish_step(before);
    ++steps_here;
    if (wall_clock_check_.due({run_.sim.step, run_.sim.strain, 0}) || phases_.phase() != before)
      status = housekeeping(before, steps_here);
  };
  // Steps until the run ends or stops, or until the analyses have work.
  const auto steps = [&] {
    while (!phases_.done() && !status) {
      before = phases_.phase();
      run_.sim.advance(sample_hook);
      analyses_due = after_step();
      if (analyses_due) return;
      finish();
    }
  };
  ThreadTeam& team = ThreadTeam::shared();
  while (!phases_.done() && !status) {
    team.hold(run_.threads, steps);
    if (analyses_due) {
      analyses_.after_step(run_);
      analyses_due = false;
      finish();
    }
  }
  return status ? *status : finish_run();
}

/// The run is done: the last progress line, summary.json with the result block, the final
/// checkpoint, and the warnings (on stderr even with --quiet: a run that went wrong never ends
/// silently).
int RunDriver::finish_run() {
  const Moment end = moment();
  progress_.account(end, Phase::Done);
  progress_.print(run_, phases_, end, true);
  recorder_.flush();
  std::vector<std::string> warnings;
  if (SummaryWriter::due(phases_)) {
    const io::SummaryJson summary = summary_.write(run_, phases_, progress_, recorder_, analyses_);
    if (const auto* w = std::get_if<std::vector<std::string>>(summary.find("warnings")))
      warnings = *w;
    if (!run_.options.quiet)
      std::fprintf(stderr, "%s", result_block(summary, run_.options.out_dir).c_str());
  }
  write_checkpoint();
  // Warnings reach stderr even with --quiet: a run that went wrong never ends silently.
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return run_.options.strict && !warnings.empty() ? kExitWarnings : 0;
}

}  // namespace

int automatic_thread_count(std::int64_t grains, int cores) {
  return static_cast<int>(
      std::clamp<std::int64_t>(grains / kGrainsPerAutomaticThread, 1, std::max(cores, 1)));
}

int run_scene(const SceneConfig& config, const RunOptions& options) {
  RunDriver driver(config, options);
  return driver.execute();
}

}  // namespace shearcell
