// A run directory over its life (INTERFACE.md, "Run directories"): nothing finished is
// overwritten, a run stopped before its first checkpoint is taken over by a fresh one, --resume
// reads the directory's own config.toml, a transient still running may change the window's length,
// `analyze` writes beside the run's results, and `info` on a checkpoint leads with where it stands.
#include <gtest/gtest.h>

#include <string>

#include "cli_helpers.h"
#include "src/io/h5md_writer.h"
#include "src/io/hdf5.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

using testing::fresh_directory;
using testing::read_text;
using testing::shearcell;
using testing::write_text;

class RunDirectory : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_directory(::testing::UnitTest::GetInstance()->current_test_info()->name());
    write_text(dir_ / "scene.toml", testing::kTinyScene);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  testing::CommandResult run(const std::string& args) {
    return shearcell("run '" + (dir_ / "scene.toml").string() + "' --out '" + out().string() +
                         "' --quiet --threads 1 " + args,
                     dir_);
  }
  testing::CommandResult resume(const std::string& args) {
    return shearcell("run --resume --out '" + out().string() + "' --quiet " + args, dir_);
  }
  std::filesystem::path out() const { return dir_ / "out"; }
  std::filesystem::path dir_;
};

TEST_F(RunDirectory, AFinishedRunIsNeverOverwritten) {
  std::filesystem::create_directories(out());
  write_text(out() / "summary.json", "{\"precious\": 1}\n");
  const auto r = run("");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("summary.json"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(out() / "summary.json"), "{\"precious\": 1}\n");
}

TEST_F(RunDirectory, ARunStoppedBeforeItsFirstCheckpointIsTakenOverByAFreshRun) {
  // What a run killed during its preparation leaves: config.toml and run.h5, no checkpoint.
  std::filesystem::create_directories(out());
  write_text(out() / "run.h5", "partial");
  write_text(out() / "config.toml", "partial");
  auto r = resume("");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("without --resume"), std::string::npos) << r.err;
  r = run("");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out() / "summary.json"));
  EXPECT_EQ(io::H5mdReader(out() / "run.h5").grain_count(),
            std::get<std::int64_t>(*io::SummaryJson::read(out() / "summary.json").find("grains")));
}

TEST_F(RunDirectory, ResumeReadsTheDirectorysConfigAndMayLengthenAWindowNotYetBegun) {
  ASSERT_EQ(run("--stop-after-steps 500").status, 0);
  const auto info = shearcell("info '" + (out() / "checkpoint.h5").string() + "'", dir_);
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_EQ(info.out.find("  phase   prepare"), info.out.find('\n') + 1) << info.out;
  EXPECT_NE(info.out.find("  step    "), std::string::npos) << info.out;
  // No config on the command line: the directory's own, with the window lengthened.
  auto r = resume("--set run.measure_strain=0.8");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto summary = io::SummaryJson::read(out() / "summary.json");
  EXPECT_NEAR(std::get<double>(*summary.find("strain_measured")), 0.8, 0.01);
  EXPECT_NE(read_text(out() / "config.toml").find("measure_strain = 0.8"), std::string::npos)
      << "config.toml records what ran";
  // The same run made in one go gives the same numbers, bit for bit.
  const auto straight = shearcell("run '" + (dir_ / "scene.toml").string() + "' --out '" +
                                      (dir_ / "straight").string() +
                                      "' --quiet --threads 1 --set run.measure_strain=0.8",
                                  dir_);
  ASSERT_EQ(straight.status, 0) << straight.err;
  const auto reference = io::SummaryJson::read(dir_ / "straight" / "summary.json");
  for (const char* key : {"effective_friction", "packing_fraction", "diffusivity", "vortex_size"})
    EXPECT_EQ(std::get<double>(*summary.find(key)), std::get<double>(*reference.find(key))) << key;
  // Once the window has begun (here: done), it grows only by whole blocks of the width it was
  // laid out with, 0.8 / 5 (test_window_lengthening.cpp): 1.2 is not one.
  r = resume("--set run.measure_strain=1.2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("run.measure_strain"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("blocks of 0.16 strain"), std::string::npos) << r.err;
  // And a key that changes the scene is refused at any time, naming the keys that may change.
  r = resume("--set contact.friction=0.3");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("contact.friction"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("run.threads"), std::string::npos) << r.err;
}

TEST_F(RunDirectory, AnalyzeWritesBesideTheRunsOwnResults) {
  ASSERT_EQ(run("").status, 0);
  const std::string before = read_text(out() / "summary.json");
  const auto r =
      shearcell("analyze '" + out().string() + "' --quiet --set analysis.bin_width=0.2", dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_text(out() / "summary.json"), before) << "the run's own results stay";
  const auto offline = io::SummaryJson::read(out() / "analysis.json");
  EXPECT_EQ(std::get<double>(*offline.find("analysis_bin_width")), 0.2);
  EXPECT_TRUE(offline.contains("vortex_size"));
  EXPECT_TRUE(offline.contains("diffusivity"));
  const auto file = h5::open_file(out() / "run.h5", h5::Access::kReadOnly);
  EXPECT_TRUE(h5::exists(file, "analysis/offline/pair_correlation/g"));
  EXPECT_TRUE(h5::exists(file, "analysis/pair_correlation/g"));
}

}  // namespace
}  // namespace shearcell
