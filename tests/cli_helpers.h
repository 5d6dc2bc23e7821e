#pragma once
// Driving the shearcell executable from tests, as a user or a script would.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>

namespace shearcell::testing {

/// A small scene (about 80 grains, frames every 0.1 strain, 4 vortex snapshots) that runs end to
/// end in a few seconds.
inline constexpr const char* kTinyScene = R"(
[cell]
height = 8.0
aspect = 1.25
[flow]
inertial_number = 0.1
[run]
steady_strain = 0.3
measure_strain = 0.6
[output]
frame_interval = 0.1
checkpoint_minutes = 100.0
[analysis]
snapshots = 4
fit_from = 0.05
)";

struct CommandResult {
  int status = -1;
  std::string err;
  std::string out;
};

/// An empty scratch directory of this name under the temporary directory (one per process);
/// pair it with a RemoveOnExit so that it goes when the test does.
inline std::filesystem::path fresh_directory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("shearcell-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Removes a directory and everything in it when it goes out of scope, whether the test passed,
/// failed or returned early from an ASSERT:
///   const auto dir = fresh_directory("name");
///   const RemoveOnExit cleanup(dir);
class RemoveOnExit {
 public:
  explicit RemoveOnExit(std::filesystem::path dir) : dir_(std::move(dir)) {}
  ~RemoveOnExit() {
    std::error_code ignored;  // never throws from a destructor; a leftover is not a test failure
    std::filesystem::remove_all(dir_, ignored);
  }
  RemoveOnExit(const RemoveOnExit&) = delete;
  RemoveOnExit& operator=(const RemoveOnExit&) = delete;

 private:
  std::filesystem::path dir_;
};

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

/// Runs `shearcell ARGS` (a shell fragment), capturing stderr and stdout.
inline CommandResult shearcell(const std::string& args, const std::filesystem::path& scratch) {
  const auto err = scratch / "stderr.txt", out = scratch / "stdout.txt";
  const std::string cmd = std::string("'") + SHEARCELL_BINARY + "' " + args + " > '" +
                          out.string() + "' 2> '" + err.string() + "'";
  const int raw = std::system(cmd.c_str());
  CommandResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  r.err = read_text(err);
  r.out = read_text(out);
  return r;
}

}  // namespace shearcell::testing
