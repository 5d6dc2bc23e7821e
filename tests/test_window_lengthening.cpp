// A measured window lengthened on --resume (INTERFACE.md, "--resume"): the snapshot plan and the
// block counts of a lengthened window, then end to end on the tiny scene: a finished run resumed
// with twice its run.measure_strain finishes a window twice as long, with the blocks, MSD origins,
// snapshots and frames documented; lengthening mid-window, in two steps or with an interruption
// gives the same run bit for bit; what is refused exits 2 and leaves the directory as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "cli_helpers.h"
#include "src/engine/block_statistics.h"
#include "src/engine/snapshot_schedule.h"
#include "src/io/hdf5.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

using testing::fresh_directory;
using testing::read_text;
using testing::shearcell;
using testing::write_text;

TEST(WindowLengthening, SnapshotPlanRepeatsTheLaidOutStretchAndKeepsWhatAShorterWindowPlanned) {
  for (const double frame_interval : {0.0, 0.1, 0.25}) {
    const SnapshotPlan laid_out = plan_snapshots(
        0.6, frame_interval > 0 ? frame_strains(0.6, frame_interval) : std::vector<double>{}, 4, 7);
    const SnapshotPlan same = plan_window_snapshots(0.6, 0.6, frame_interval, 4, 7);
    EXPECT_EQ(same.strains, laid_out.strains) << "interval " << frame_interval;
    EXPECT_EQ(same.frames, laid_out.frames) << "interval " << frame_interval;

    const SnapshotPlan twice = plan_window_snapshots(0.6, 1.2, frame_interval, 4, 7);
    const SnapshotPlan longer = plan_window_snapshots(0.6, 1.5, frame_interval, 4, 7);
    EXPECT_EQ(twice.strains.size(), 8u) << "the laid-out count in each stretch";
    EXPECT_TRUE(std::is_sorted(longer.strains.begin(), longer.strains.end()));
    const std::vector<double> frames =
        frame_interval > 0 ? frame_strains(1.5, frame_interval) : std::vector<double>{};
    for (std::size_t k = 0; k < longer.strains.size(); ++k) {
      EXPECT_LT(longer.strains[k], 1.5);
      if (longer.frames[k] >= 0) {  // a snapshot on a frame is at that frame's strain exactly
        EXPECT_EQ(longer.strains[k], frames.at(static_cast<std::size_t>(longer.frames[k])));
      }
    }
    // Every snapshot of the shorter window is in the longer one's plan, and the second stretch
    // has its own (not a copy of the first shifted).
    for (std::size_t k = 0; k < twice.strains.size(); ++k) {
      bool found = false;
      for (std::size_t m = 0; m < longer.strains.size() && !found; ++m)
        found = longer.strains[m] == twice.strains[k] && longer.frames[m] == twice.frames[k];
      EXPECT_TRUE(found) << "snapshot " << k << " interval " << frame_interval;
    }
    EXPECT_NE(twice.strains[4] - 0.6, twice.strains[0]);
  }
}

TEST(WindowLengthening, BlockCountKeepsTheLaidOutWidth) {
  EXPECT_EQ(extended_block_count(25, 25), 25);
  EXPECT_EQ(extended_block_count(25, 50), 50);
  EXPECT_EQ(extended_block_count(0.6, 1.2), 10) << "5 blocks of 0.12, twice";
  EXPECT_EQ(extended_block_count(0.6, 0.84), 7);
  EXPECT_EQ(extended_block_count(40, 80), 50) << "25 blocks of 1.6, twice: past the cap of 25";
  EXPECT_FALSE(extended_block_count(0.6, 1.0)) << "not a whole number of blocks of 0.12";
  EXPECT_FALSE(extended_block_count(25, 50.5));
}

/// Every file of a directory (not the test's own scratch), name -> bytes.
std::map<std::string, std::string> files_of(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    out[entry.path().filename().string()] = read_text(entry.path());
  return out;
}

template <class T>
std::vector<T> read(const std::filesystem::path& file, const std::string& path) {
  const auto f = h5::open_file(file, h5::Access::kReadOnly);
  return h5::read_all<T>(h5::open_dataset(f, path));
}

double number(const io::SummaryJson& s, const char* key) {
  return s.number(key);
}

/// The same value, NaN equal to NaN (null in summary.json), every other double bit for bit.
bool same_value(const io::SummaryJson::Value& a, const io::SummaryJson::Value& b) {
  const auto* x = std::get_if<double>(&a);
  const auto* y = std::get_if<double>(&b);
  if (x && y) return std::bit_cast<std::uint64_t>(*x) == std::bit_cast<std::uint64_t>(*y);
  return a == b;
}

/// Every key of `a` but the wall-clock ones has the same value in `b`, and the keys are the same.
void expect_same_figures(const io::SummaryJson& a, const io::SummaryJson& b);

class LengthenedRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fresh_directory(::testing::UnitTest::GetInstance()->current_test_info()->name());
    write_text(dir_ / "scene.toml", testing::kTinyScene);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  testing::CommandResult run(const std::string& out, const std::string& args = "") {
    return shearcell("run '" + (dir_ / "scene.toml").string() + "' --out '" +
                         (dir_ / out).string() + "' --quiet --threads 1 " + args,
                     dir_);
  }
  testing::CommandResult resume(const std::string& out, const std::string& args) {
    return shearcell("run --resume --out '" + (dir_ / out).string() + "' --quiet " + args, dir_);
  }
  std::filesystem::path dir_;
};

// Summary keys that depend on the wall clock, not on the run.
bool wall_clock_key(const std::string& key) {
  return key == "wall_seconds" || key == "transient_wall_fraction" ||
         key == "particle_steps_per_second" || key == "analysis_wall_seconds" ||
         key == "analysis_cost_fraction";
}

void expect_same_figures(const io::SummaryJson& a, const io::SummaryJson& b) {
  ASSERT_EQ(a.entries().size(), b.entries().size());
  for (std::size_t k = 0; k < a.entries().size(); ++k) {
    const auto& [key, value] = a.entries()[k];
    ASSERT_EQ(key, b.entries()[k].first);
    if (!wall_clock_key(key)) {
      EXPECT_TRUE(same_value(value, b.entries()[k].second)) << key;
    }
  }
}

TEST_F(LengthenedRun, AFinishedRunResumedWithTwiceItsWindowMeasuresTwiceAsLong) {
  ASSERT_EQ(run("out").status, 0);
  const auto out = dir_ / "out";
  const auto finished = io::SummaryJson::read(out / "summary.json");
  const auto finished_frames = read<std::int64_t>(out / "run.h5", "particles/grains/position/step");
  const auto finished_positions = read<double>(out / "run.h5", "particles/grains/position/value");
  const auto finished_origins =
      read<std::int64_t>(out / "checkpoint.h5", "integers/analysis/msd/samples");
  const auto finished_lag_count =
      read<std::int64_t>(out / "checkpoint.h5", "integers/analysis/msd/lag_count");

  const auto r = resume("out", "--set run.measure_strain=1.2");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto s = io::SummaryJson::read(out / "summary.json");
  EXPECT_NEAR(number(s, "strain_measured"), 1.2, 0.01);
  EXPECT_NEAR(number(finished, "strain_measured"), 0.6, 0.01);
  // Blocks: the laid-out 5 of 0.12, appended to 10 of the same width.
  EXPECT_EQ(std::get<std::int64_t>(*finished.find("measure_blocks")), 5);
  EXPECT_EQ(std::get<std::int64_t>(*s.find("measure_blocks")), 10);
  EXPECT_EQ(number(s, "measure_block_strain"), number(finished, "measure_block_strain"));
  EXPECT_EQ(number(s, "measure_layout_strain"), 0.6);
  // Snapshots: analysis.snapshots per laid-out stretch; no warning for having more.
  EXPECT_EQ(number(s, "vortex_snapshots"), 2 * number(finished, "vortex_snapshots"));
  EXPECT_EQ(std::get<std::vector<std::string>>(*s.find("warnings")), std::vector<std::string>{});
  // MSD: the same lags and fit range, about twice the origins and pairs per lag.
  EXPECT_EQ(number(s, "msd_fit_until_strain"), number(finished, "msd_fit_until_strain"));
  const auto lags = read<double>(out / "run.h5", "analysis/msd/lag_time");
  EXPECT_EQ(lags.size(), finished_lag_count.size());
  const auto origins = read<std::int64_t>(out / "checkpoint.h5", "integers/analysis/msd/samples");
  const auto lag_count =
      read<std::int64_t>(out / "checkpoint.h5", "integers/analysis/msd/lag_count");
  EXPECT_NEAR(static_cast<double>(origins[1]), 2.0 * static_cast<double>(finished_origins[1]), 2);
  ASSERT_EQ(lag_count.size(), finished_lag_count.size());
  for (std::size_t k = 0; k < lag_count.size(); ++k)
    EXPECT_GT(lag_count[k], finished_lag_count[k]) << "lag " << k;
  // Frames: those written stay, the same spacing continues (0 .. 1.1 every 0.1: 12).
  const auto frames = read<std::int64_t>(out / "run.h5", "particles/grains/position/step");
  const auto positions = read<double>(out / "run.h5", "particles/grains/position/value");
  EXPECT_EQ(finished_frames.size(), 6u);
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_TRUE(std::equal(finished_frames.begin(), finished_frames.end(), frames.begin()));
  EXPECT_TRUE(std::equal(finished_positions.begin(), finished_positions.end(), positions.begin()));
  for (std::size_t k = 1; k < frames.size(); ++k) EXPECT_GT(frames[k], frames[k - 1]);
  const auto frame_strain = read<double>(out / "run.h5", "observables/strain/value");
  EXPECT_FALSE(frame_strain.empty());
  // The snapshots on frames name frames that exist, at those frames' steps.
  const auto label_steps = read<std::int64_t>(out / "run.h5", "analysis/vortices/label_steps");
  const auto label_frames = read<std::int64_t>(out / "run.h5", "analysis/vortices/label_frames");
  ASSERT_EQ(label_steps.size(), 8u);
  for (std::size_t k = 0; k < label_frames.size(); ++k)
    if (label_frames[k] >= 0) {
      EXPECT_EQ(frames.at(static_cast<std::size_t>(label_frames[k])), label_steps[k]);
    }
  // config.toml and the checkpoint record the new target.
  EXPECT_NE(read_text(out / "config.toml").find("measure_strain = 1.2"), std::string::npos);
  const auto info = shearcell("info '" + (out / "checkpoint.h5").string() + "'", dir_);
  EXPECT_NE(info.out.find("of 1.2 strains measured"), std::string::npos) << info.out;
}

TEST_F(LengthenedRun, LengtheningMidWindowAfterItsEndInTwoStepsOrInterruptedGivesOneRun) {
  ASSERT_EQ(run("after").status, 0);
  const auto window_start =
      read<std::int64_t>(dir_ / "after" / "checkpoint.h5", "integers/driver/measure_start_step");
  const auto end = read<std::int64_t>(dir_ / "after" / "checkpoint.h5", "integers/sim/step");
  ASSERT_EQ(resume("after", "--set run.measure_strain=1.2").status, 0);
  const long long middle = (window_start.at(0) + end.at(0)) / 2;
  ASSERT_EQ(run("middle", "--stop-after-steps " + std::to_string(middle)).status, 0);
  ASSERT_EQ(resume("middle", "--set run.measure_strain=1.2").status, 0);

  // And a lengthened run interrupted and resumed as it is continues bit for bit.
  ASSERT_EQ(run("interrupted").status, 0);
  ASSERT_EQ(resume("interrupted", "--set run.measure_strain=1.2 --stop-after-steps 2000").status,
            0);
  ASSERT_EQ(resume("interrupted", "").status, 0);

  // And so does one lengthened in two steps, 0.96 (8 blocks) first, each after the end.
  ASSERT_EQ(run("twice").status, 0);
  ASSERT_EQ(resume("twice", "--set run.measure_strain=0.96").status, 0);
  ASSERT_EQ(resume("twice", "--set run.measure_strain=1.2").status, 0);

  const auto after = io::SummaryJson::read(dir_ / "after" / "summary.json");
  for (const char* other : {"middle", "interrupted", "twice"}) {
    SCOPED_TRACE(other);
    expect_same_figures(after, io::SummaryJson::read(dir_ / other / "summary.json"));
  }
  for (const char* path :
       {"particles/grains/position/value", "particles/grains/velocity/value",
        "observables/stress/value", "observables/frame_displacement_y/value", "analysis/msd/value",
        "analysis/pair_correlation/g", "analysis/vortices/labels"})
    for (const char* other : {"middle", "interrupted", "twice"})
      EXPECT_TRUE(read<double>(dir_ / "after" / "run.h5", path) ==
                  read<double>(dir_ / other / "run.h5", path))
          << path << " of " << other;
  for (const char* other : {"middle", "interrupted", "twice"})
    EXPECT_EQ(read<std::int64_t>(dir_ / "after" / "run.h5", "analysis/vortices/label_steps"),
              read<std::int64_t>(dir_ / other / "run.h5", "analysis/vortices/label_steps"))
        << other;
}

TEST_F(LengthenedRun, RefusedLengthsLeaveTheDirectoryAsItWas) {
  ASSERT_EQ(run("out").status, 0);
  const auto out = dir_ / "out";
  const auto before = files_of(out);
  struct Case {
    const char* value;
    const char* says;
  };
  for (const Case& c : {Case{"0.5", "shorter than the checkpointed run's measured window (0.6)"},
                        Case{"1", "does not end on a block"}, Case{"0.66", "0.12 strain wide"}}) {
    const auto r = resume("out", std::string("--set run.measure_strain=") + c.value);
    EXPECT_EQ(r.status, 2) << c.value << ": " << r.err;
    EXPECT_NE(r.err.find(std::string("run.measure_strain = ") + c.value), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("allowed: 0.6 (as checkpointed) or longer, in whole blocks of 0.12"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_TRUE(files_of(out) == before) << "the directory changed: " << c.value;
  }
  // Past the window's start the transient's cap is fixed as before.
  const auto r = resume("out", "--set run.steady_strain_max=30");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("run.steady_strain_max"), std::string::npos) << r.err;
  EXPECT_TRUE(files_of(out) == before) << "the directory changed";
  // The same length on a finished run: it is done; summary.json and /analysis are written again,
  // with the same figures, and nothing is measured.
  const auto finished = io::SummaryJson::read(out / "summary.json");
  ASSERT_EQ(resume("out", "--set run.measure_strain=0.6").status, 0);
  expect_same_figures(finished, io::SummaryJson::read(out / "summary.json"));
  EXPECT_EQ(read<std::int64_t>(out / "run.h5", "particles/grains/position/step").size(), 6u);
}

}  // namespace
}  // namespace shearcell
