#pragma once
// A persistent team of worker threads that runs the step's two passes (parallel_passes.h) and
// the list builds.
//
// Why not an OpenMP region per pass: a libgomp region starts its workers with a futex wake (a
// system call, dear on a paravirtualised VM) and ends in a barrier that wakes again, and a step
// opens two regions, a fixed cost that weighs most on small cells. Here a launch is one
// cache-line handoff each way: the workers spin on an epoch counter between jobs and make no
// system call while they do. `Launch/Team` against `Launch/OpenMP` (bench_kernels) measures the
// launch, `FullStep/*/N:1600/threads:2` what it means for a step.
//
// Spinning workers hold their cores. So they spin only for a while after each job (spin_time,
// longer than the gap between two passes), then sleep on the epoch (std::atomic::wait, a futex;
// the next launch then pays one wake). Nothing of the step runs on OpenMP's own threads (list
// builds and re-sorts run on this team too): libgomp's workers spin after each region as well,
// and a spinning thread of either pool would take a core from the other's. The analyses, which
// keep OpenMP, park the team first (park()).
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <utility>
#include <vector>

#include "kernels/range_split.h"

namespace shearcell {

class ThreadTeam {
 public:
  /// The process's team, created on first use; its workers end at exit.
  static ThreadTeam& shared();

  ThreadTeam() = default;
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  /// Calls job(t) once for every t in [0, threads) and returns when all calls have: t = 0 on
  /// the caller, the others on the workers, concurrently (the team grows or shrinks to
  /// threads - 1 workers first). When the team cannot take the job, the calls run on the caller
  /// one after another in order of t: one thread; a call from inside a job; a call while another
  /// caller's job runs. An exception from index 0 leaves run() once the other indices are done;
  /// one from another index ends the process (std::terminate), as from an OpenMP region.
  template <class Job>
  void run(int threads, const Job& job) {
    auto invoke = [](const void* context, int t) { (*static_cast<const Job*>(context))(t); };
    if (threads <= 1 || !try_launch(threads, invoke, &job))
      for (int t = 0; t < threads; ++t) job(t);
  }

  /// Runs body(t, first, last) for every share t of [0, n) (split_range, kernels/range_split.h),
  /// as run() does.
  template <class Body>
  void run_split(int threads, std::size_t n, const Body& body) {
    run(threads, [&](int t) {
      const auto [first, last] = split_range(n, t, threads);
      body(t, first, last);
    });
  }

  /// How long a worker spins after a job before it sleeps.
  void set_spin_time(std::chrono::microseconds spin) { spin_ns_.store(spin.count() * 1000); }
  /// Sends the spinning workers to sleep now; the next run wakes them.
  void park() { parked_.store(true, std::memory_order_relaxed); }

  /// Workers now running (threads - 1 of the last run that launched).
  int workers() const { return static_cast<int>(workers_.size()); }
  /// Times a worker went to sleep, over the team's life (a test's window on the spin time).
  std::int64_t sleeps() const { return sleeps_.load(); }

 private:
  using Invoke = void (*)(const void* job, int t);
  /// Runs the job on the team and the caller; false, having run nothing, if the team is taken.
  bool try_launch(int threads, Invoke invoke, const void* job);
  /// Returns once every worker is done with the current job.
  void wait_for_workers();
  void resize(int workers);
  void work(int t, std::uint32_t seen);
  /// Waits for the epoch to leave `seen` (spin, then sleep); returns the new epoch.
  std::uint32_t await_epoch(std::uint32_t seen);

  std::vector<std::thread> workers_;
  // The epoch and the job it posts (written by the caller before it bumps the epoch) share one
  // cache line: a worker that sees the new epoch has the job with it, one transfer and not two.
  alignas(64) std::atomic<std::uint32_t> epoch_{0};
  bool quit_ = false;
  Invoke invoke_ = nullptr;
  const void* job_ = nullptr;
  alignas(64) std::atomic<int> remaining_{0};  ///< workers still in the current job
  alignas(64) std::atomic<int> sleepers_{0};
  std::atomic<bool> parked_{false};
  std::atomic<bool> busy_{false};
  std::atomic<std::int64_t> spin_ns_{50'000};
  std::atomic<std::int64_t> sleeps_{0};
};

}  // namespace shearcell
