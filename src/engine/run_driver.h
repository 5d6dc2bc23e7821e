#pragma once
// A run from config to summary: preparation (random placement, isotropic compression to P or to
// the target packing), shear to steady state, the measured window, and the files of INTERFACE.md.
// Checkpoints hold the whole state, so `--resume` continues bit for bit.
#include <cstdint>
#include <filesystem>
#include <string>

#include "src/config/scene_config.h"
#include "src/engine/stop_signal.h"  // install_stop_handlers, for run_scene's callers

namespace shearcell {

struct RunOptions {
  std::filesystem::path out_dir;
  int threads = 0;  ///< overrides run.threads when > 0
  bool resume = false;
  bool quiet = false;
  /// Any warning of the finished run (summary.json `warnings`) makes the exit status 3.
  bool strict = false;
  /// Stop after this many steps in this process, as if interrupted (tests of resume); < 0: never.
  long long stop_after_steps = -1;
};

/// `run.threads = 0` uses every core, but at most one thread per this many grains: below it each
/// pass's launch, hand-overs and last unit (a few microseconds) weigh against a step of a few tens,
/// and a second thread can cost more than it saves (FullStep/*/threads:2 against threads:1 in
/// bench/bench_kernels.cpp; docs/performance.md, "Threads and N"). INTERFACE.md states it.
inline constexpr std::int64_t kGrainsPerAutomaticThread = 1500;
int automatic_thread_count(std::int64_t grains, int cores);

/// Exit status of a finished run with warnings under RunOptions::strict.
inline constexpr int kExitWarnings = 3;

/// Runs the scene; returns the exit status (0 done, 3 done with warnings under --strict, 1
/// failure, 130/143 interrupted by SIGINT/SIGTERM after writing a checkpoint). Throws InputError
/// for bad input before any work.
int run_scene(const SceneConfig& config, const RunOptions& options);

}  // namespace shearcell
