// The command line as users and scripts rely on it (INTERFACE.md): bad input exits 2 with one
// message naming the key and the value and loses nothing already written; a run split by
// restarts equals the run without one, bit for bit, and so does a run on any number of threads.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "cli_helpers.h"
#include "kernels/segment_sums.h"
#include "src/engine/run_driver.h"
#include "src/io/checkpoint_file.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

using testing::fresh_directory;
using testing::read_text;
using testing::shearcell;
using testing::write_text;

using testing::kTinyScene;

struct BadInput {
  const char* name;
  const char* config;     // appended to the tiny scene
  const char* args;       // extra arguments
  const char* must_name;  // the message must contain this
};

class Cli : public ::testing::TestWithParam<BadInput> {};

TEST_P(Cli, ConfigErrorsExitTwoWithOneMessageNamingTheKey) {
  const BadInput& c = GetParam();
  const auto dir = fresh_directory(std::string("bad-") + c.name);
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", std::string(c.config));
  const auto r = shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                               (dir / "out").string() + "' --quiet " + c.args,
                           dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(c.must_name), std::string::npos) << r.err;
  // One message: a single line.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "run.h5"));
}

INSTANTIATE_TEST_SUITE_P(
    EachClass, Cli,
    ::testing::Values(
        BadInput{"unknown", "[contact]\nfrictoin = 0.5\n", "", "contact.friction"},
        BadInput{"type", "[cell]\nheight = \"tall\"\n", "", "cell.height"},
        BadInput{"range", "[contact]\nrestitution = 1.5\n", "", "contact.restitution"},
        BadInput{"syntax", "[contact\nrestitution = 0.5\n", "", "syntax"},
        BadInput{"inconsistent", "[flow]\npressure_control = false\n", "", "flow.packing_fraction"},
        BadInput{"override", "", "--set contact.friction=-1", "contact.friction"},
        BadInput{"override_form", "", "--set contact.friction", "contact.friction"},
        BadInput{"tiny_cell", "[cell]\nheight = 3.0\n", "", "cell.height"},
        BadInput{"threads", "", "--threads -3", "threads"},
        BadInput{"near_interval_with_counted_far_pairs", "",
                 "--set analysis.far_pairs=counted --set analysis.near_pair_interval=3",
                 "analysis.near_pair_interval"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Cli, MissingConfigAndUnwritableOutputAreRefused) {
  const auto dir = fresh_directory("refused");
  const testing::RemoveOnExit cleanup(dir);
  auto r = shearcell("run '" + (dir / "nope.toml").string() + "' --quiet", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("nope.toml"), std::string::npos) << r.err;
  write_text(dir / "scene.toml", kTinyScene);
  write_text(dir / "a-file", "x");
  r = shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                    (dir / "a-file" / "sub").string() + "' --quiet",
                dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

TEST(Cli, AnExistingRunIsNeverOverwritten) {
  const auto dir = fresh_directory("existing");
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", kTinyScene);
  std::filesystem::create_directories(dir / "out");
  write_text(dir / "out" / "run.h5", "precious");
  write_text(dir / "out" / "checkpoint.h5", "precious");
  const auto r = shearcell(
      "run '" + (dir / "scene.toml").string() + "' --out '" + (dir / "out").string() + "' --quiet",
      dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(dir / "out" / "run.h5"), "precious");
  EXPECT_EQ(read_text(dir / "out" / "checkpoint.h5"), "precious");
}

TEST(Cli, ForeignAndCorruptedCheckpointsAreRefused) {
  const auto dir = fresh_directory("foreign");
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", kTinyScene);
  std::filesystem::create_directories(dir / "out");
  write_text(dir / "out" / "checkpoint.h5", "this is not HDF5");
  auto r = shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                         (dir / "out").string() + "' --resume --quiet",
                     dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("checkpoint"), std::string::npos) << r.err;
  r = shearcell("info '" + (dir / "out" / "checkpoint.h5").string() + "'", dir);
  EXPECT_EQ(r.status, 2) << r.err;
}

TEST(Cli, CheckpointWhoseForceSumsDoNotFitItsListIsRefused) {
  // The force sums the next grain pass adds up are stored per grain and per far pair; sums of the
  // wrong size for the stored list are a corrupted file, refused before anything is overwritten.
  const auto dir = fresh_directory("force_sums");
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", kTinyScene);
  const std::string run = "run '" + (dir / "scene.toml").string() + "' --out '" +
                          (dir / "out").string() + "' --quiet --threads 1";
  auto r = shearcell(run + " --stop-after-steps 2000", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto path = dir / "out" / "checkpoint.h5";
  io::CheckpointData data = io::read_checkpoint(path);
  ASSERT_TRUE(data.reals.count("list/near_fx"));
  ASSERT_FALSE(data.reals.count("list/fx")) << "runs keep no per-pair forces";
  data.reals["list/near_fx"].pop_back();
  io::write_checkpoint_atomically(path, data);
  r = shearcell(run + " --resume", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("corrupted checkpoint"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "summary.json"));
}

/// Every dataset of a run file, by name, as doubles (frames and observables).
std::map<std::string, std::vector<double>> run_contents(const std::filesystem::path& file) {
  std::map<std::string, std::vector<double>> out;
  const io::H5mdReader reader(file);
  for (std::int64_t k = 0; k < reader.frame_count(); ++k) {
    const auto f = reader.read_frame(k);
    const std::string p = "frame" + std::to_string(k) + "/";
    out[p + "x"] = f.x;
    out[p + "y"] = f.y;
    out[p + "vx"] = f.vx;
    out[p + "vy"] = f.vy;
    out[p + "omega"] = f.omega;
    out[p + "edges"] = {f.edges[0][0], f.edges[0][1], f.edges[1][0],
                        f.edges[1][1], f.time,        static_cast<double>(f.step)};
  }
  for (const auto& name : reader.observable_names()) {
    const auto o = reader.read_observable(name);
    out["obs/" + name] = o.value;
    out["obs/" + name + "/time"] = o.time;
  }
  return out;
}

std::map<std::string, double> summary_without_timing(const std::filesystem::path& file) {
  auto m = io::SummaryJson::read_numbers(file);
  for (const char* k :
       {"wall_seconds", "particle_steps_per_second", "threads", "analysis_wall_seconds",
        "analysis_cost_fraction", "transient_wall_fraction"})
    m.erase(k);
  return m;
}

void check_restart_is_bit_identical(const std::string& directory, const std::string& scene_text) {
  const auto dir = fresh_directory(directory);
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", scene_text);
  const std::string scene = "'" + (dir / "scene.toml").string() + "'";
  auto r = shearcell(
      "run " + scene + " --out '" + (dir / "straight").string() + "' --quiet --threads 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto steps = static_cast<long long>(
      io::SummaryJson::read_numbers(dir / "straight" / "summary.json").at("steps"));
  ASSERT_GT(steps, 10000);
  // Interrupted twice: once during preparation, once in the measured window.
  const std::string split =
      "run " + scene + " --out '" + (dir / "split").string() + "' --quiet --threads 1";
  r = shearcell(split + " --stop-after-steps " + std::to_string(steps / 2), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_FALSE(std::filesystem::exists(dir / "split" / "summary.json"));
  r = shearcell(split + " --resume --stop-after-steps " + std::to_string(steps / 2 - 1500), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = shearcell(split + " --resume", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto sa = summary_without_timing(dir / "straight" / "summary.json");
  const auto sb = summary_without_timing(dir / "split" / "summary.json");
  ASSERT_EQ(sa.size(), sb.size());
  for (const auto& [key, value] : sa) {
    ASSERT_TRUE(sb.count(key)) << key;
    // Bit for bit (NaN, for a figure the window is too short for, equals NaN).
    EXPECT_TRUE(value == sb.at(key) || (std::isnan(value) && std::isnan(sb.at(key)))) << key;
  }
  EXPECT_TRUE(std::isfinite(sa.at("diffusivity")));
  EXPECT_TRUE(std::isfinite(sa.at("vortex_size")));
  const auto a = run_contents(dir / "straight" / "run.h5");
  const auto b = run_contents(dir / "split" / "run.h5");
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, values] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(values == b.at(name)) << name << " differs after a restart";
  }
  EXPECT_GT(a.size(), 20u);
}

TEST(Cli, RestartIsBitIdentical) {
  ASSERT_NO_FATAL_FAILURE(check_restart_is_bit_identical("restart", kTinyScene));
}

// The vortex tracker is checkpointed: tracks, stays and the last frame's vortices continue.
TEST(Cli, RestartWithVortexTracksIsBitIdentical) {
  ASSERT_NO_FATAL_FAILURE(check_restart_is_bit_identical(
      "restart_tracks", std::string(kTinyScene) + "tracking = true\ntrack_interval = 0.01\n"));
}

// A quick run with tracking on writes the lifetime, rotation and step keys, each with its error.
TEST(Cli, VortexTracksWriteTheirKeysWithErrors) {
  const auto dir = fresh_directory("tracks");
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml",
             std::string(kTinyScene) + "tracking = true\ntrack_interval = 0.01\n");
  const auto r = shearcell(
      "run '" + (dir / "scene.toml").string() + "' --out '" + (dir / "out").string() + "' --quiet",
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto s = io::SummaryJson::read_numbers(dir / "out" / "summary.json");
  for (const char* key :
       {"vortex_lifetime", "vortex_lifetime_ti", "vortex_rotation_over_shear_rate", "vortex_step",
        "vortex_drift_over_d_shear_rate"}) {
    ASSERT_TRUE(s.count(key)) << key;
    ASSERT_TRUE(s.count(std::string(key) + "_err")) << key;
    EXPECT_TRUE(std::isfinite(s.at(key))) << key;
    EXPECT_TRUE(std::isfinite(s.at(std::string(key) + "_err"))) << key;
    EXPECT_GT(s.at(std::string(key) + "_err"), 0.0) << key;
  }
  EXPECT_GT(s.at("vortex_lifetime"), 0.0);
  EXPECT_NEAR(s.at("vortex_lifetime_ti"), s.at("vortex_lifetime") / s.at("shear_rate"), 1e-9);
  EXPECT_EQ(s.at("vortex_track_frames"), 61);  // 0.6 strain every 0.01, both ends
  for (const char* key : {"vortex_merges_per_strain", "vortex_splits_per_strain",
                          "vortex_lifetime_censored_fraction", "vortex_lifetime_completed"})
    EXPECT_TRUE(s.count(key)) << key;
  const io::H5mdReader reader(dir / "out" / "run.h5");
  EXPECT_TRUE(reader.has_analysis_array("vortex_tracks/observations"));
  EXPECT_TRUE(reader.has_analysis_array("vortex_tracks/tracks"));
}

// A frictionless list carries each pair's contact distance, which a checkpoint does not hold: the
// load derives it again (NeighborList::index_pairs).
TEST(Cli, FrictionlessRestartIsBitIdentical) {
  ASSERT_NO_FATAL_FAILURE(check_restart_is_bit_identical(
      "restart_frictionless", std::string("[contact]\nfriction = 0.0\n") + kTinyScene));
}

// Under the normal-stress servo the contact virial feeds back into H, so this needs the
// reductions, too, to be independent of the thread count: they are formed per force segment and
// per grain block and summed in that order (parallel_passes.h). The scene spans several segments,
// and 3 threads on this 2-core machine make uneven shares and work taken from other shares.
TEST(Cli, PressureControlledRunIsIdenticalForAnyThreadCount) {
  const auto dir = fresh_directory("threads");
  const testing::RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", R"(
[cell]
height = 24.0
aspect = 1.5
[flow]
inertial_number = 0.1
[run]
steady_strain = 0.05
measure_strain = 0.1
[output]
frame_interval = 0.05
[analysis]
snapshots = 2
fit_from = 0.02
tracking = true
track_interval = 0.02
)");
  const std::string scene = "'" + (dir / "scene.toml").string() + "'";
  for (int threads : {1, 2, 3, 0}) {
    const auto r =
        shearcell("run " + scene + " --out '" + (dir / std::to_string(threads)).string() +
                      "' --quiet --threads " + std::to_string(threads),
                  dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const auto one = run_contents(dir / "1" / "run.h5");
  ASSERT_GT(one.at("frame0/x").size(), 3 * kForceSegment) << "the scene must span several segments";
  // Threads asked for are threads used; "every core" gives a scene this small one thread (at most
  // one per 1,500 grains).
  EXPECT_EQ(io::SummaryJson::read_numbers(dir / "3" / "summary.json").at("threads"), 3);
  ASSERT_LT(one.at("frame0/x").size(), 1500u);
  EXPECT_EQ(io::SummaryJson::read_numbers(dir / "0" / "summary.json").at("threads"), 1);
  const auto s1 = summary_without_timing(dir / "1" / "summary.json");
  for (const char* threads : {"2", "3", "0"}) {
    const auto other = run_contents(dir / threads / "run.h5");
    ASSERT_EQ(one.size(), other.size());
    for (const auto& [name, values] : one)
      EXPECT_TRUE(values == other.at(name)) << name << " differs with " << threads << " threads";
    const auto s = summary_without_timing(dir / threads / "summary.json");
    // (A run this short fits no diffusivity: those entries are NaN in both.)
    for (const auto& [key, value] : s1)
      EXPECT_TRUE(value == s.at(key) || (std::isnan(value) && std::isnan(s.at(key))))
          << key << " with " << threads << " threads: " << value << " against " << s.at(key);
  }
}

// A run with no MSD and no saved frames does not track each grain's own y motion (the grain pass
// skips that array): the flow itself must not notice. Same scene with the MSD on and off, no
// frames: every observable row and every rheology figure of the summary equal, bit for bit.
TEST(Cli, UntrackedDisplacementLeavesTheFlowUnchanged) {
  const auto dir = fresh_directory("untracked");
  const testing::RemoveOnExit cleanup(dir);
  const std::string base = R"(
[cell]
height = 8.0
aspect = 1.25
[flow]
inertial_number = 0.1
[run]
steady_strain = 0.1
measure_strain = 0.2
[output]
frame_interval = 0.0
[analysis]
vortices = false
fit_from = 0.05
)";
  for (const char* msd : {"true", "false"}) {
    write_text(dir / (std::string(msd) + ".toml"), base + "msd = " + msd + "\n");
    const auto r = shearcell("run '" + (dir / (std::string(msd) + ".toml")).string() + "' --out '" +
                                 (dir / msd).string() + "' --quiet --threads 1",
                             dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const auto on = run_contents(dir / "true" / "run.h5");
  const auto off = run_contents(dir / "false" / "run.h5");
  std::size_t compared = 0;
  for (const auto& [name, values] : off) {
    ASSERT_TRUE(on.count(name)) << name;
    EXPECT_TRUE(values == on.at(name)) << name << " differs without the displacement tracking";
    ++compared;
  }
  EXPECT_GT(compared, 4u) << "the runs should share their observable rows";
  const auto s_on = summary_without_timing(dir / "true" / "summary.json");
  const auto s_off = summary_without_timing(dir / "false" / "summary.json");
  for (const char* key : {"steps", "inertial_number", "effective_friction", "packing_fraction",
                          "coordination", "velocity_fluctuation", "list_builds"}) {
    ASSERT_TRUE(s_on.count(key) && s_off.count(key)) << key;
    EXPECT_EQ(s_on.at(key), s_off.at(key)) << key;
  }
}

}  // namespace
}  // namespace shearcell

namespace shearcell {
namespace {

TEST(Cli, AutomaticThreadRuleIsTheDocumentedOne) {
  // INTERFACE.md states the rule of run.threads = 0; the constant the engine uses must be it.
  const std::string doc =
      testing::read_text(std::filesystem::path(SHEARCELL_SOURCE_DIR) / "INTERFACE.md");
  const std::string grains = std::to_string(kGrainsPerAutomaticThread);
  const std::string written =
      grains.substr(0, grains.size() - 3) + "," + grains.substr(grains.size() - 3);
  EXPECT_NE(doc.find("at most one per " + written + " grains"), std::string::npos) << written;
  EXPECT_EQ(automatic_thread_count(kGrainsPerAutomaticThread - 1, 8), 1);
  EXPECT_EQ(automatic_thread_count(2 * kGrainsPerAutomaticThread, 8), 2);
  EXPECT_EQ(automatic_thread_count(100 * kGrainsPerAutomaticThread, 2), 2);
}

}  // namespace
}  // namespace shearcell
