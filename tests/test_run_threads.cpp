// The thread count of a run has one owner, OpenMP: `--threads N` and `run.threads` set it,
// OMP_NUM_THREADS caps the automatic count, and the step's threads are OpenMP's own, the ones
// OpenMP's affinity display (OMP_DISPLAY_AFFINITY) reports.
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <sstream>
#include <string>

#include "cli_helpers.h"

namespace shearcell {
namespace {

using testing::fresh_directory;
using testing::shearcell;
using testing::write_text;

/// The OpenMP threads a few steps of a 3,619-grain scene ran on (enough grains for two automatic
/// threads), from libgomp's affinity lines: their "thread of team" labels.
std::set<std::string> step_threads(const std::filesystem::path& dir, const char* omp_num_threads,
                                   const std::string& options) {
  write_text(dir / "scene.toml", "[cell]\nheight = 60.0\n");
  setenv("OMP_DISPLAY_AFFINITY", "true", 1);
  setenv("OMP_AFFINITY_FORMAT", "affinity: thread %n of %N", 1);
  if (omp_num_threads)
    setenv("OMP_NUM_THREADS", omp_num_threads, 1);
  else
    unsetenv("OMP_NUM_THREADS");
  const auto out = dir / ("out" + std::string(omp_num_threads ? omp_num_threads : "") + options);
  const auto r = shearcell("run '" + (dir / "scene.toml").string() + "' --out '" + out.string() +
                               "' --quiet --stop-after-steps 20 " + options,
                           dir);
  unsetenv("OMP_DISPLAY_AFFINITY");
  unsetenv("OMP_AFFINITY_FORMAT");
  unsetenv("OMP_NUM_THREADS");
  EXPECT_EQ(r.status, 0) << r.err;
  std::set<std::string> threads;
  std::istringstream lines(r.err + r.out);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("affinity: ", 0) == 0) threads.insert(line.substr(10));
  return threads;
}

TEST(RunThreads, OmpNumThreadsSetsTheAutomaticCount) {
  const auto dir = fresh_directory("run_threads_auto");
  const testing::RemoveOnExit cleanup(dir);
  EXPECT_EQ(step_threads(dir, "2", ""), (std::set<std::string>{"thread 0 of 2", "thread 1 of 2"}));
  // One thread opens no region at all: nothing to display.
  EXPECT_TRUE(step_threads(dir, "1", "").empty());
}

TEST(RunThreads, TheThreadsOptionOverridesOmpNumThreads) {
  const auto dir = fresh_directory("run_threads_option");
  const testing::RemoveOnExit cleanup(dir);
  EXPECT_EQ(step_threads(dir, "1", "--threads 2"),
            (std::set<std::string>{"thread 0 of 2", "thread 1 of 2"}));
  EXPECT_TRUE(step_threads(dir, "2", "--threads 1").empty());
}

}  // namespace
}  // namespace shearcell
