// What a finished run says about itself (INTERFACE.md, "Warnings"): every warning of
// run_warnings.h on a summary made by hand, and end to end: the warnings in summary.json and on
// stderr, --strict's exit status 3, the result block, how the transient ended, the snapshot count
// with and without frames, and the resolved config when grains.count sets the cell.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "cli_helpers.h"
#include "src/config/config_loader.h"
#include "src/engine/run_warnings.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

using testing::fresh_directory;
using testing::read_text;
using testing::shearcell;
using testing::write_text;

/// A summary of a sound run at I = 0.1 with every analysis.
io::SummaryJson sound_summary() {
  io::SummaryJson s;
  s.set("inertial_number", 0.1013);
  s.set("inertial_number_err", 0.0012);
  s.set("pressure_ratio", 0.975);
  s.set("pressure_ratio_err", 0.024);
  s.set("steady_end", "detected");
  s.set("diffusivity", 0.0021);
  s.set("diffusivity_err", 0.0002);
  s.set("vortex_size", 2.4);
  s.set("vortex_size_err", 0.05);
  s.set("vortex_snapshots", 100);
  s.set("vortex_count", 68.0);
  return s;
}

bool any_contains(const std::vector<std::string>& warnings, const std::string& part) {
  for (const auto& w : warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

TEST(RunWarnings, ASoundRunHasNone) {
  EXPECT_TRUE(run_warnings(sound_summary(), SceneConfig{}).empty());
}

TEST(RunWarnings, TheTransientEndingAtItsCapIsFlagged) {
  io::SummaryJson s = sound_summary();
  s.set("steady_end", "cap");
  const auto w = run_warnings(s, SceneConfig{});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("steady state not detected"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("run.steady_strain_max = 20"), std::string::npos) << w[0];
  s.set("steady_end", "fixed");  // a fixed transient was asked for: nothing to say
  EXPECT_TRUE(run_warnings(s, SceneConfig{}).empty());
}

TEST(RunWarnings, StressAndInertialNumberOffTargetAreFlaggedBeyondErrorAndTolerance) {
  SceneConfig c;
  c.flow.inertial_number = 10;
  io::SummaryJson s = sound_summary();
  s.set("pressure_ratio", 46.0);
  s.set("pressure_ratio_err", 3.0);
  s.set("inertial_number", 1.47);
  s.set("inertial_number_err", 0.05);
  const auto w = run_warnings(s, c);
  EXPECT_TRUE(any_contains(w, "sigma_yy / P = 46 +/- 3")) << w.size();
  EXPECT_TRUE(any_contains(w, "measured I = 1.47"));
  EXPECT_TRUE(any_contains(w, "flow.inertial_number = 10"));
  // 4 % off with a 0.5 % error: inside the 5 % tolerance. 9 % off: beyond it.
  c.flow.inertial_number = 1.0;
  s = sound_summary();
  s.set("inertial_number", 1.04);
  s.set("inertial_number_err", 0.005);
  EXPECT_TRUE(run_warnings(s, c).empty());
  s.set("inertial_number", 0.91);
  EXPECT_TRUE(any_contains(run_warnings(s, c), "measured I = 0.91"));
  // Constant volume imposes no stress: nothing to compare.
  c.flow.pressure_control = false;
  EXPECT_TRUE(run_warnings(s, c).empty());
}

TEST(RunWarnings, MissingDiffusivityAndVortexSizeSayWhyAndWhatToChange) {
  SceneConfig c;
  c.run.measure_strain = 10;
  io::SummaryJson s = sound_summary();
  s.set("diffusivity", NAN);
  s.set("diffusivity_err", NAN);
  auto w = run_warnings(s, c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("run.measure_strain = 10 gives 2"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("raise run.measure_strain above 10"), std::string::npos) << w[0];
  s = sound_summary();
  s.set("diffusivity_err", NAN);
  EXPECT_TRUE(any_contains(run_warnings(s, SceneConfig{}), "diffusivity_err is null"));
  s = sound_summary();
  s.set("vortex_size", NAN);
  s.set("vortex_size_err", NAN);
  s.set("vortex_count", 0.0);
  w = run_warnings(s, SceneConfig{});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("vortex_size is null"), std::string::npos);
  s = sound_summary();
  s.set("vortex_snapshots", 8);
  EXPECT_TRUE(any_contains(run_warnings(s, SceneConfig{}), "used 8 snapshots, fewer than"));
  // An analysis that is off reports nothing and warns of nothing.
  c = SceneConfig{};
  c.analysis.msd = c.analysis.vortices = false;
  s = sound_summary();
  s.set("diffusivity", NAN);
  s.set("vortex_size", NAN);
  EXPECT_TRUE(run_warnings(s, c).empty());
}

TEST(RunWarnings, TheResultBlockNamesTheDirectoryAndTheFiguresWithErrors) {
  io::SummaryJson s = sound_summary();
  s.set("strain_steady", 2.5);
  s.set("strain_measured", 25.0);
  const std::string b = result_block(s, "out/quick");
  EXPECT_NE(b.find("result: out/quick"), std::string::npos) << b;
  EXPECT_NE(b.find("0.1013 +/- 0.0012"), std::string::npos) << b;
  EXPECT_NE(b.find("detected at strain 2.5"), std::string::npos) << b;
}

// ---- End to end -------------------------------------------------------------------------------

const char* kScene = R"(
[cell]
height = 8.0
aspect = 1.25
[flow]
inertial_number = 0.1
[run]
steady_strain = 0.3
measure_strain = 0.6
[output]
checkpoint_minutes = 100.0
[analysis]
snapshots = 6
fit_from = 0.05
)";

struct Ran {
  testing::CommandResult result;
  io::SummaryJson summary;
};

Ran run_scene_with(const std::filesystem::path& dir, const std::string& name,
                   const std::string& args) {
  write_text(dir / "scene.toml", kScene);
  // Options before the config as well as after it.
  Ran r{shearcell("run " + args + " '" + (dir / "scene.toml").string() + "' --out '" +
                      (dir / name).string() + "' --threads 1",
                  dir),
        {}};
  if (std::filesystem::exists(dir / name / "summary.json"))
    r.summary = io::SummaryJson::read(dir / name / "summary.json");
  return r;
}

std::vector<std::string> warnings_of(const io::SummaryJson& s) {
  const auto* w = s.find("warnings");
  return w ? std::get<std::vector<std::string>>(*w) : std::vector<std::string>{"(no warnings key)"};
}

TEST(RunOutcome, WarningsReachSummaryAndStderrAndStrictExitsThree) {
  const auto dir = fresh_directory("outcome-warn");
  const testing::RemoveOnExit cleanup(dir);
  // A fit range that starts beyond a fifth of the window: no diffusivity.
  const Ran r = run_scene_with(dir, "a", "--set analysis.fit_from=0.5");
  ASSERT_EQ(r.result.status, 0) << r.result.err;
  const auto w = warnings_of(r.summary);
  ASSERT_TRUE(any_contains(w, "diffusivity is null")) << r.result.err;
  EXPECT_NE(r.result.err.find("warning: diffusivity is null"), std::string::npos) << r.result.err;
  EXPECT_NE(r.result.err.find("result: "), std::string::npos) << r.result.err;
  const Ran strict = run_scene_with(dir, "b", "--strict --quiet --set analysis.fit_from=0.5");
  EXPECT_EQ(strict.result.status, 3) << strict.result.err;
  EXPECT_NE(strict.result.err.find("warning: diffusivity is null"), std::string::npos);
  EXPECT_EQ(strict.result.err.find("result: "), std::string::npos) << "--quiet: no result block";
  const Ran clean = run_scene_with(dir, "c", "--strict --quiet");
  EXPECT_EQ(clean.result.status, 0) << clean.result.err;
  EXPECT_TRUE(warnings_of(clean.summary).empty()) << warnings_of(clean.summary)[0];
}

TEST(RunOutcome, AnInertialNumberTheServoCannotHoldWarns) {
  const auto dir = fresh_directory("outcome-inertial");
  const testing::RemoveOnExit cleanup(dir);
  const Ran r = run_scene_with(dir, "a", "--quiet --set flow.inertial_number=10");
  ASSERT_EQ(r.result.status, 0) << r.result.err;
  const auto w = warnings_of(r.summary);
  EXPECT_TRUE(any_contains(w, "mean sigma_yy / P = ")) << r.result.err;
  EXPECT_TRUE(any_contains(w, "off the target flow.inertial_number = 10")) << r.result.err;
}

TEST(RunOutcome, SteadyDetectedOnlyWhenDetected) {
  const auto dir = fresh_directory("outcome-steady");
  const testing::RemoveOnExit cleanup(dir);
  const Ran fixed = run_scene_with(dir, "fixed", "--quiet");
  ASSERT_EQ(fixed.result.status, 0) << fixed.result.err;
  EXPECT_FALSE(std::get<bool>(*fixed.summary.find("steady_detected")));
  EXPECT_EQ(std::get<std::string>(*fixed.summary.find("steady_end")), "fixed");
  // The cap reached before the detector's minimum of blocks: "cap", and a warning.
  const Ran capped = run_scene_with(
      dir, "capped", "--quiet --set run.steady_strain=auto --set run.steady_strain_max=0.5");
  ASSERT_EQ(capped.result.status, 0) << capped.result.err;
  EXPECT_FALSE(std::get<bool>(*capped.summary.find("steady_detected")));
  EXPECT_EQ(std::get<std::string>(*capped.summary.find("steady_end")), "cap");
  EXPECT_TRUE(any_contains(warnings_of(capped.summary), "steady state not detected"));
}

TEST(RunOutcome, SnapshotCountDoesNotDependOnSavedFrames) {
  const auto dir = fresh_directory("outcome-snapshots");
  const testing::RemoveOnExit cleanup(dir);
  // 0.6 strains at 0.2 between frames: 3 frames for 6 snapshots.
  const Ran framed = run_scene_with(dir, "framed", "--quiet --set output.frame_interval=0.2");
  const Ran bare = run_scene_with(dir, "bare", "--quiet");
  ASSERT_EQ(framed.result.status, 0) << framed.result.err;
  ASSERT_EQ(bare.result.status, 0) << bare.result.err;
  EXPECT_EQ(std::get<std::int64_t>(*framed.summary.find("vortex_snapshots")), 6);
  EXPECT_EQ(std::get<std::int64_t>(*bare.summary.find("vortex_snapshots")), 6);
}

TEST(RunOutcome, AGrainCountIsWhatConfigTomlRecordsNotAnUnusedHeight) {
  const auto dir = fresh_directory("outcome-count");
  const testing::RemoveOnExit cleanup(dir);
  const Ran r = run_scene_with(dir, "a", "--quiet --set grains.count=120");
  ASSERT_EQ(r.result.status, 0) << r.result.err;
  EXPECT_EQ(std::get<std::int64_t>(*r.summary.find("grains")), 120);
  const std::string resolved = read_text(dir / "a" / "config.toml");
  EXPECT_EQ(resolved.find("\nheight = "), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("height is not used: grains.count sets the cell size"),
            std::string::npos);
  // The recorded config reads back as the same scene, so it resumes.
  const SceneConfig again = parse_config(resolved, "config.toml");
  EXPECT_EQ(again.grains.count, 120);
  const auto resumed = shearcell("run --resume --quiet --out '" + (dir / "a").string() + "'", dir);
  EXPECT_EQ(resumed.status, 0) << resumed.err;
}

}  // namespace
}  // namespace shearcell
