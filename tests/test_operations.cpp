// The operations of a run (run_driver.cpp) and when each acts: the Trigger type on its three
// clocks, and per operation its trigger (phase control's settle rule and phase ends, the recorder's
// rows and frames, the analyses, progress, checkpoints, the summary) and the checkpointed config
// comparison.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "src/config/config_loader.h"
#include "src/engine/analysis_operation.h"
#include "src/engine/checkpoint_operation.h"
#include "src/engine/output_recorder.h"
#include "src/engine/phase_control.h"
#include "src/engine/progress_meter.h"
#include "src/engine/run_context.h"
#include "src/engine/summary_writer.h"
#include "src/engine/trigger.h"

namespace shearcell {
namespace {

const char* kTinyScene = R"(
[cell]
height = 8.0
aspect = 1.25
[run]
steady_strain = 0.3
measure_strain = 0.6
threads = 1
[output]
frame_interval = 0.1
checkpoint_minutes = 0.05
)";

RunContext tiny_run(const std::string& extra = "") {
  RunOptions options;
  options.out_dir = std::filesystem::temp_directory_path() / "shearcell-test-operations";
  options.quiet = true;
  return RunContext(parse_config(std::string(kTinyScene) + extra, "tiny"), options);
}

Moment at_step(std::int64_t step) {
  return {step, 0.0, 0.0};
}
Moment at_strain(double strain) {
  return {0, strain, 0.0};
}
Moment at_wall(double seconds) {
  return {0, 0.0, seconds};
}

TEST(Operations, TriggerPeriodicFiresAtMultiplesOfItsPeriod) {
  const Trigger t = Trigger::periodic(64);
  EXPECT_TRUE(t.due(at_step(0)));
  EXPECT_FALSE(t.due(at_step(63)));
  EXPECT_TRUE(t.due(at_step(64)));
  EXPECT_FALSE(t.due(at_step(65)));
  EXPECT_TRUE(t.due(at_step(128)));
}

TEST(Operations, TriggerAfterStepsCountsFromItsLastFiring) {
  Trigger t = Trigger::after_steps(10);
  EXPECT_FALSE(t(at_step(9)));
  EXPECT_TRUE(t(at_step(12)));
  EXPECT_EQ(t.step_mark(), 12);
  EXPECT_FALSE(t(at_step(21)));
  EXPECT_TRUE(t(at_step(22)));
}

TEST(Operations, TriggerAtStrainFiresOnceTheStrainIsReached) {
  Trigger t = Trigger::at_strain(0.25);
  EXPECT_FALSE(t.due(at_strain(0.2499)));
  EXPECT_TRUE(t.due(at_strain(0.25)));
  t.set_strain(0.5);
  EXPECT_FALSE(t.due(at_strain(0.3)));
  EXPECT_FALSE(Trigger::never().due({1 << 20, 1e9, 1e9}));
}

TEST(Operations, TriggerEveryMinutesCountsWallTimeFromItsMark) {
  Trigger t = Trigger::every_minutes(0.5);
  t.mark(at_wall(10.0));
  EXPECT_FALSE(t(at_wall(39.9)));
  EXPECT_TRUE(t(at_wall(40.0)));
  EXPECT_FALSE(t(at_wall(69.0)));
  EXPECT_TRUE(t(at_wall(70.5)));
}

TEST(Operations, PhaseControlSettleRuleNeedsAnUnbrokenHold) {
  double since = -1;
  EXPECT_FALSE(held_for(true, 1.0, 5.0, since));
  EXPECT_EQ(since, 1.0);
  EXPECT_FALSE(held_for(true, 6.0, 5.0, since));   // not longer than the hold yet
  EXPECT_FALSE(held_for(false, 6.5, 5.0, since));  // a break starts it again
  EXPECT_LT(since, 0);
  EXPECT_FALSE(held_for(true, 7.0, 5.0, since));
  EXPECT_TRUE(held_for(true, 12.5, 5.0, since));
  const PhaseThresholds t;
  EXPECT_EQ(t.pressure_tolerance, 0.02);
  EXPECT_EQ(t.pressure_hold, 5.0);
}

TEST(Operations, PhaseControlPhasesEndWhereTheirTriggersSay) {
  RunContext run = tiny_run();
  PhaseControl phases;
  phases.start_prepare(run);
  ASSERT_EQ(phases.phase(), Phase::Prepare);
  Simulation& sim = run.sim;
  // Prepare: the pressure within 2 % of P for more than 5 t_i.
  sim.filtered_pressure = 1.01;
  sim.time = 1.0;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::None);
  sim.time = 6.0;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::None);
  sim.time = 6.5;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::ShearStarted);
  EXPECT_EQ(phases.phase(), Phase::Steady);
  EXPECT_EQ(sim.strain, 0.0);
  // Steady: until run.steady_strain.
  sim.strain = 0.29;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::None);
  sim.strain = 0.3;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::MeasureStarted);
  EXPECT_EQ(phases.measure_start_strain(), 0.3);
  EXPECT_EQ(phases.steady_strain(), 0.3);
  // Measure: run.measure_strain more; the summary is written once done.
  EXPECT_FALSE(SummaryWriter::due(phases));
  sim.strain = 0.85;
  phases.end_measure_if_done(run);
  EXPECT_FALSE(phases.done());
  sim.strain = 0.3 + 0.6;
  phases.end_measure_if_done(run);
  EXPECT_TRUE(phases.done());
  EXPECT_TRUE(SummaryWriter::due(phases));
}

TEST(Operations, PhaseControlPreparationStopsAtTheTimeCap) {
  RunContext run = tiny_run();
  PhaseControl phases;
  phases.start_prepare(run);
  run.sim.filtered_pressure = 2.0;
  run.sim.time = 2000.0;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::None);
  run.sim.time = 2000.5;
  EXPECT_EQ(phases.after_step(run), PhaseControl::Event::ShearStarted);
}

TEST(Operations, OutputRecorderRowsCloseEveryObservableIntervalOfSteps) {
  const RunContext run = tiny_run();
  OutputRecorder recorder(run);
  const std::int64_t n = run.scene.observable_steps;
  ASSERT_GT(n, 1);
  Sample s;
  s.step = n - 1;
  recorder.on_sample(s, Phase::Steady);
  EXPECT_TRUE(recorder.pending().rows.empty());
  s.step = n;
  recorder.on_sample(s, Phase::Steady);
  const std::size_t per_row = recorder.pending().rows.size();
  EXPECT_EQ(per_row,
            8u);  // strain, phase, cell_height, offset, stress, packing, coordination, kinetic
  EXPECT_EQ(recorder.row_trigger().step_mark(), n);
  s.step = 2 * n - 1;
  recorder.on_sample(s, Phase::Steady);
  EXPECT_EQ(recorder.pending().rows.size(), per_row);
  s.step = 2 * n + 3;
  recorder.on_sample(s, Phase::Measure);
  EXPECT_EQ(recorder.pending().rows.size(), 2 * per_row);
}

TEST(Operations, OutputRecorderFramesAtFrameIntervalStrainsOfTheWindow) {
  RunContext run = tiny_run();
  PhaseControl phases;
  phases.start_prepare(run);
  OutputRecorder recorder(run);
  const double start = 1.5;
  EXPECT_EQ(recorder.frame_trigger(start).kind(), Trigger::Kind::AtStrain);
  run.sim.strain = 1.49;
  recorder.after_step(run, start);
  EXPECT_EQ(recorder.frames_written(), 0);
  run.sim.strain = 1.5;
  recorder.after_step(run, start);  // the window's first frame, at strain 0
  EXPECT_EQ(recorder.frames_written(), 1);
  recorder.after_step(run, start);
  EXPECT_EQ(recorder.frames_written(), 1);
  EXPECT_FALSE(recorder.frame_trigger(start).due(at_strain(1.55)));
  EXPECT_TRUE(recorder.frame_trigger(start).due(at_strain(1.61)));
  // Six frames in a window of 0.6 at 0.1 (0 to 0.5: snapshot_schedule.h); then none.
  for (int k = 0; k < 20; ++k) {
    run.sim.strain = start + 0.05 * k;
    recorder.after_step(run, start);
  }
  EXPECT_EQ(recorder.frames_written(), 6);
  EXPECT_FALSE(recorder.frame_trigger(start).due(at_strain(1e9)));
}

TEST(Operations, AnalysisOperationRunsEveryStepOfTheWindowWhenAsked) {
  for (std::int64_t step : {1, 2, 3, 64, 65})
    EXPECT_TRUE(AnalysisOperation::trigger().due(at_step(step)));
  RunContext run = tiny_run("[analysis]\nmsd = false\nvortices = false\n");
  AnalysisOperation analyses;
  analyses.start(run);
  EXPECT_FALSE(analyses.active());
}

TEST(Operations, ProgressMeterPrintsEveryTwoWallClockSeconds) {
  const RunContext run = tiny_run();
  const PhaseControl phases;
  ProgressMeter progress;
  progress.start({100, 0.0, 10.0});
  EXPECT_FALSE(progress.trigger().due({164, 0.0, 11.9}));
  EXPECT_TRUE(progress.trigger().due({164, 0.0, 12.0}));
  progress.print(run, phases, {164, 0.0, 12.5}, false);  // quiet: marks, prints nothing
  EXPECT_EQ(progress.trigger().step_mark(), 164);
  EXPECT_FALSE(progress.trigger().due({200, 0.0, 14.0}));
  progress.print(run, phases, {200, 0.0, 13.0}, true);  // forced
  EXPECT_EQ(progress.trigger().step_mark(), 200);
  progress.account({200, 0.0, 13.0}, Phase::Measure);
  progress.account({200, 0.0, 14.0}, Phase::Steady);
  EXPECT_DOUBLE_EQ(progress.wall_seconds(), 4.0);
  EXPECT_DOUBLE_EQ(progress.measure_wall_seconds(), 3.0);
}

TEST(Operations, ProgressMeterNamesEachPhasesTargetAndTheWholeRunsEta) {
  EXPECT_EQ(format_duration(0.2), "1s");
  EXPECT_EQ(format_duration(59.01), "1m00s");
  EXPECT_EQ(format_duration(125), "2m05s");
  EXPECT_EQ(format_duration(3720), "1h02m00s");
  EXPECT_EQ(format_duration(NAN), "-");
  RunContext run = tiny_run();  // steady_strain 0.3 fixed, measure_strain 0.6
  PhaseControl phases;
  phases.start_prepare(run);
  const ProgressMeter progress;
  // A rate of one strain per second: dt gamma_dot strain per step, N grains.
  const double rate =
      static_cast<double>(run.sim.grains.size()) / (run.sim.parameters().dt * run.scene.shear_rate);
  std::string line = progress.line(run, phases, rate);
  EXPECT_NE(line.find("[prepare] t = "), std::string::npos) << line;
  EXPECT_NE(line.find("ETA run: this phase, then 1s"), std::string::npos) << line;  // 0.9 strain
  run.sim.filtered_pressure = 1.0;
  run.sim.time = 10.0;
  ASSERT_EQ(phases.after_step(run), PhaseControl::Event::None);
  run.sim.time = 16.0;
  ASSERT_EQ(phases.after_step(run), PhaseControl::Event::ShearStarted);
  run.sim.strain = 0.1;
  line = progress.line(run, phases, rate / 10);  // 0.8 strain left at 0.1 strain/s
  EXPECT_NE(line.find("[steady] strain 0.100 / 0.3 (fixed)"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA run 8s"), std::string::npos) << line;
  run.sim.strain = 0.3;
  ASSERT_EQ(phases.after_step(run), PhaseControl::Event::MeasureStarted);
  run.sim.strain = 0.5;
  line = progress.line(run, phases, rate / 10);
  EXPECT_NE(line.find("[measure] window strain 0.200 / 0.6"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA run 4s"), std::string::npos) << line;
}

TEST(Operations, CheckpointOperationWritesEveryCheckpointMinutes) {
  const RunContext run = tiny_run();
  CheckpointOperation checkpoint(run.options.out_dir / "checkpoint.h5", to_toml(run.scene.config),
                                 run.scene.config.output.checkpoint_minutes);
  checkpoint.mark(at_wall(1.0));
  EXPECT_FALSE(checkpoint.due(at_wall(3.9)));
  EXPECT_TRUE(checkpoint.due(at_wall(4.1)));  // 0.05 minutes: 3 s
  checkpoint.mark(at_wall(4.1));
  EXPECT_FALSE(checkpoint.due(at_wall(7.0)));
  EXPECT_TRUE(checkpoint.due(at_wall(7.2)));
}

TEST(Operations, CheckpointOperationComparesParsedConfigsButTheThreadCount) {
  const std::string base = to_toml(parse_config(kTinyScene, "tiny"));
  // The same scene written otherwise, or on another thread count, is the same run.
  EXPECT_FALSE(first_config_difference(base, kTinyScene));
  EXPECT_FALSE(first_config_difference(base, std::string(kTinyScene) + "[neighbor]\nskin = 0.3\n"));
  EXPECT_FALSE(
      first_config_difference(base, to_toml(parse_config(kTinyScene, "tiny", {"run.threads=2"}))));
  const auto d = first_config_difference(
      base, to_toml(parse_config(kTinyScene, "tiny", {"flow.inertial_number=0.2"})));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->rfind("flow.inertial_number", 0), 0u) << *d;
  EXPECT_NE(d->find("0.1"), std::string::npos) << *d;
  EXPECT_NE(d->find("0.2"), std::string::npos) << *d;
  const auto auto_strain = first_config_difference(
      base, to_toml(parse_config(kTinyScene, "tiny", {"run.steady_strain=auto"})));
  ASSERT_TRUE(auto_strain);
  EXPECT_EQ(auto_strain->rfind("run.steady_strain", 0), 0u) << *auto_strain;
  EXPECT_THROW(first_config_difference("[cell]\nheight = -1\n", base), InputError);
}

}  // namespace
}  // namespace shearcell
