// Lost work: SIGINT and SIGTERM make a run checkpoint and stop (exit 130 / 143); after kill -9 a
// resumed run loses at most one checkpoint interval; either way the resumed run equals the
// uninterrupted one bit for bit. Also: truncated and corrupted checkpoints are refused on resume.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "cli_helpers.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

const char* kScene = R"(
[cell]
height = 8.0
aspect = 1.25
[flow]
inertial_number = 0.1
[run]
steady_strain = 0.5
measure_strain = 60.0
[output]
frame_interval = 1.0
checkpoint_minutes = 0.004
[analysis]
snapshots = 10
)";

/// Starts `shearcell run` in the background; returns its pid.
pid_t start_run(const std::filesystem::path& config, const std::filesystem::path& out) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string c = config.string(), o = out.string();
    execl(SHEARCELL_BINARY, SHEARCELL_BINARY, "run", c.c_str(), "--out", o.c_str(), "--quiet",
          "--threads", "1", static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int wait_status(pid_t pid) {
  int raw = 0;
  waitpid(pid, &raw, 0);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
}

std::map<std::string, double> without_timing(const std::filesystem::path& f) {
  auto m = io::SummaryJson::read_numbers(f);
  for (const char* k : {"wall_seconds", "particle_steps_per_second", "analysis_wall_seconds",
                        "analysis_cost_fraction", "transient_wall_fraction"})
    m.erase(k);
  return m;
}

void expect_same(const std::map<std::string, double>& a, const std::map<std::string, double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a)
    EXPECT_TRUE(v == b.at(k) || (std::isnan(v) && std::isnan(b.at(k)))) << k;
}

class Interrupt : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(testing::fresh_directory("interrupt"));
    testing::write_text(*dir_ / "scene.toml", kScene);
    const auto r = testing::shearcell("run '" + (*dir_ / "scene.toml").string() + "' --out '" +
                                          (*dir_ / "straight").string() + "' --quiet --threads 1",
                                      *dir_);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() {
    if (dir_ != nullptr) std::filesystem::remove_all(*dir_);
    delete dir_;
    dir_ = nullptr;
  }
  static std::filesystem::path* dir_;

  void interrupt_and_resume(int sig, int expected_status, const std::string& name) {
    const auto out = *dir_ / name;
    const pid_t pid = start_run(*dir_ / "scene.toml", out);
    // Let it get into the run and write a checkpoint or two.
    for (int k = 0; k < 100 && !std::filesystem::exists(out / "checkpoint.h5"); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    kill(pid, sig);
    const auto killed = std::filesystem::file_time_type::clock::now();
    EXPECT_EQ(wait_status(pid), expected_status);
    ASSERT_TRUE(std::filesystem::exists(out / "checkpoint.h5"));
    // At most one checkpoint interval (0.004 min = 0.24 s, plus a loaded machine's slack) is lost.
    const double age = std::chrono::duration<double>(
                           killed - std::filesystem::last_write_time(out / "checkpoint.h5"))
                           .count();
    EXPECT_LT(age, 0.24 + 1.0) << "the newest checkpoint is " << age << " s older than the signal";
    ASSERT_FALSE(std::filesystem::exists(out / "summary.json"))
        << "the run finished before the signal";
    const auto r = testing::shearcell("run '" + (*dir_ / "scene.toml").string() + "' --out '" +
                                          out.string() + "' --quiet --threads 1 --resume",
                                      *dir_);
    ASSERT_EQ(r.status, 0) << r.err;
    expect_same(without_timing(*dir_ / "straight" / "summary.json"),
                without_timing(out / "summary.json"));
  }
};
std::filesystem::path* Interrupt::dir_ = nullptr;

TEST_F(Interrupt, SigintCheckpointsAndResumesBitForBit) {
  ASSERT_NO_FATAL_FAILURE(interrupt_and_resume(SIGINT, 130, "sigint"));
}
TEST_F(Interrupt, SigtermCheckpointsAndResumesBitForBit) {
  ASSERT_NO_FATAL_FAILURE(interrupt_and_resume(SIGTERM, 143, "sigterm"));
}
TEST_F(Interrupt, KillNineLosesAtMostOneIntervalAndResumesBitForBit) {
  ASSERT_NO_FATAL_FAILURE(interrupt_and_resume(SIGKILL, 128 + SIGKILL, "kill9"));
}

TEST_F(Interrupt, TruncatedOrCorruptedCheckpointIsRefused) {
  const auto out = *dir_ / "straight";
  const auto original = testing::read_text(out / "checkpoint.h5");
  for (const char* damage : {"truncate", "flip"}) {
    const auto copy = *dir_ / (std::string("damaged-") + damage);
    std::filesystem::remove_all(copy);
    std::filesystem::copy(out, copy);
    std::string bytes = original;
    if (std::string(damage) == "truncate")
      bytes.resize(bytes.size() / 2);
    else
      bytes[bytes.size() * 3 / 4] ^= 0x5a;
    testing::write_text(copy / "checkpoint.h5", bytes);
    const auto r = testing::shearcell("run '" + (*dir_ / "scene.toml").string() + "' --out '" +
                                          copy.string() + "' --quiet --resume",
                                      *dir_);
    EXPECT_EQ(r.status, 2) << damage << ": " << r.err;
    EXPECT_NE(r.err.find("checkpoint"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
}  // namespace shearcell
