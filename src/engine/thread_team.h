#pragma once
// The threads of the step: OpenMP's own, held in one parallel region for a run of steps.
//
// hold(threads, body) opens one `#pragma omp parallel` region; its thread 0 runs body() and its
// other threads wait there for the jobs that run() posts from body. A job is handed over through
// one cache line (an epoch counter with the job beside it), so a pass starts without a system
// call: a libgomp region per pass would start its workers with a futex wake and end in a
// barrier, twice a step, a fixed cost that weighs most on small cells. Outside a hold, run()
// opens a region of its own per job: correct, only dearer.
//
// Waiting threads spin on the epoch for spin_time after each job (longer than the gap between
// two passes), then sleep on it (std::atomic::wait, a futex; the next job then pays one wake), so
// that a long serial stretch of body (a checkpoint) leaves the cores free. There is no other
// pool: the thread count is OpenMP's (omp_set_num_threads, OMP_NUM_THREADS) and OMP_PROC_BIND
// and OMP_PLACES place the step's threads, as they place any OpenMP code's. Code that opens
// OpenMP regions itself (the analyses) runs outside the hold: a region opened inside it would be
// nested and get one thread.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>

#include "kernels/range_split.h"

namespace shearcell {

class ThreadTeam {
 public:
  /// The process's team, which the step, the list builds and the run driver use.
  static ThreadTeam& shared();

  ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  /// Runs body() on the caller as thread 0 of one OpenMP region of `threads` threads, whose
  /// other threads run the jobs body posts with run(); returns once body has and the region has
  /// closed. An exception from body leaves hold() after the region has closed. Inside a hold of
  /// this team on its thread 0, body runs in that hold. Without a region (body runs on the
  /// caller, its run()s as outside a hold): threads <= 1, a hold from inside a job or another
  /// OpenMP region, and a team another thread holds.
  template <class Body>
  void hold(int threads, const Body& body) {
    auto invoke = [](const void* context) { (*static_cast<const Body*>(context))(); };
    hold_region(threads, invoke, &body);
  }

  /// Calls job(t) once for every t in [0, threads) and returns when all calls have, t = 0 on
  /// the caller. Inside a hold of this team, on its thread 0: on the region's threads (index t
  /// on thread t mod the region's size). Elsewhere: on a region opened for this job. On the
  /// caller, one after another in order of t: threads <= 1, and a call from inside a job. An
  /// exception from index 0 leaves run() once the other threads are done; one from another
  /// index ends the process (std::terminate), as from any OpenMP region.
  template <class Job>
  void run(int threads, const Job& job) {
    if (threads <= 1) {
      for (int t = 0; t < threads; ++t) job(t);
      return;
    }
    auto invoke = [](const void* context, int t) { (*static_cast<const Job*>(context))(t); };
    if (!try_dispatch(threads, invoke, &job)) run_region(threads, invoke, &job);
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

  /// The threads a job should be cut for: the region's inside a hold of this team on its
  /// thread 0, otherwise OpenMP's (omp_get_max_threads).
  int threads() const;
  /// The size of the region this thread holds the team in; 0 when it holds none.
  int held_threads() const;

  /// How long a waiting thread spins after a job before it sleeps. Starts at 50 us, or 0 when
  /// OMP_WAIT_POLICY is PASSIVE.
  void set_spin_time(std::chrono::microseconds spin) { spin_ns_.store(spin.count() * 1000); }
  std::chrono::microseconds spin_time() const {
    return std::chrono::microseconds(spin_ns_.load() / 1000);
  }
  /// Times a waiting thread went to sleep, over the team's life (a test's window on the spin).
  std::int64_t sleeps() const { return sleeps_.load(); }

 private:
  using HoldInvoke = void (*)(const void* body);
  using Invoke = void (*)(const void* job, int t);
  void hold_region(int threads, HoldInvoke body, const void* context);
  /// Posts the job to the held region's threads and runs the caller's indices; false, having run
  /// nothing, unless this thread holds the team and runs no job.
  bool try_dispatch(int threads, Invoke invoke, const void* job);
  /// The job on a region of its own (or on the caller, inside a job).
  static void run_region(int threads, Invoke invoke, const void* job);
  /// Posts the epoch's next value and wakes the sleepers.
  void post();
  /// Returns once every other thread of the region is done with the current job.
  void wait_for_workers();
  /// Thread `self` of a region of `size`: runs each posted job's indices until quit.
  void serve(int self, int size, std::uint32_t seen);
  /// Waits for the epoch to leave `seen` (spin, then sleep); returns the new epoch.
  std::uint32_t await_epoch(std::uint32_t seen);

  // The epoch and the job it posts (written by thread 0 before it bumps the epoch) share one
  // cache line: a thread that sees the new epoch has the job with it, one transfer and not two.
  alignas(64) std::atomic<std::uint32_t> epoch_{0};
  bool quit_ = false;
  Invoke invoke_ = nullptr;
  const void* job_ = nullptr;
  int job_threads_ = 0;
  int region_threads_ = 0;  ///< the held region's size, written by thread 0 before any post
  alignas(64) std::atomic<int> remaining_{0};  ///< threads still in the current job
  alignas(64) std::atomic<int> sleepers_{0};
  std::atomic<bool> held_{false};
  std::atomic<std::int64_t> spin_ns_{50'000};
  std::atomic<std::int64_t> sleeps_{0};
};

}  // namespace shearcell
