#include "src/engine/thread_team.h"

#include <omp.h>
#include <strings.h>

#include <cstdlib>
#include <exception>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace shearcell {
namespace {

/// True on a thread while it runs a job or waits for one in a hold: a run() from there runs
/// inline, a hold() from there runs its body without a region.
thread_local bool in_job = false;
/// The team this thread holds (it is thread 0 of that team's region), or none.
thread_local const ThreadTeam* held_here = nullptr;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

/// How long a waiting thread spins before it also yields its core, every 64 looks: on an
/// oversubscribed machine (more runnable threads than cores: two runs at once, ctest -j) the
/// thread it waits for may be waiting for this very core.
constexpr std::chrono::microseconds kYieldAfter{20};

/// OMP_WAIT_POLICY=PASSIVE asks that waiting threads not spin (the OpenMP specification's
/// meaning, which libgomp applies to its own waits).
bool passive_wait_policy() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  return policy != nullptr && strcasecmp(policy, "passive") == 0;
}

}  // namespace

ThreadTeam& ThreadTeam::shared() {
  static ThreadTeam team;
  return team;
}

ThreadTeam::ThreadTeam() {
  if (passive_wait_policy()) spin_ns_.store(0);
}

int ThreadTeam::threads() const {
  return held_here == this ? region_threads_ : omp_get_max_threads();
}

int ThreadTeam::held_threads() const {
  return held_here == this ? region_threads_ : 0;
}

void ThreadTeam::hold_region(int threads, HoldInvoke body, const void* context) {
  bool expected = false;
  if (threads <= 1 || in_job || held_here != nullptr || omp_in_parallel() ||
      !held_.compare_exchange_strong(expected, true, std::memory_order_acquire)) {
    body(context);
    return;
  }
  // Every thread starts from this epoch: thread 0 bumps it only after the last job's threads
  // are all done with it, so no thread can miss a post, however late it enters the region.
  const std::uint32_t start = epoch_.load(std::memory_order_relaxed);
  quit_ = false;
  std::exception_ptr error;
#pragma omp parallel num_threads(threads)
  {
    const int self = omp_get_thread_num();
    if (self == 0) {
      region_threads_ = omp_get_num_threads();
      held_here = this;
      try {
        body(context);
      } catch (...) {
        error = std::current_exception();
      }
      held_here = nullptr;
      quit_ = true;
      post();
    } else {
      serve(self, omp_get_num_threads(), start);
    }
  }
  region_threads_ = 0;
  held_.store(false, std::memory_order_release);
  if (error) std::rethrow_exception(error);
}

bool ThreadTeam::try_dispatch(int threads, Invoke invoke, const void* job) {
  if (held_here != this || in_job) return false;
  const int size = region_threads_;
  if (size > 1) {
    invoke_ = invoke;
    job_ = job;
    job_threads_ = threads;
    remaining_.store(size - 1, std::memory_order_relaxed);
    post();
  }
  // Also when index 0 throws: the other threads run their parts on the caller's frame, which
  // the exception must not leave before they are done.
  struct Finish {
    ThreadTeam& team;
    int size;
    ~Finish() {
      in_job = false;
      if (size > 1) team.wait_for_workers();
    }
  };
  const Finish finish{*this, size};
  in_job = true;
  for (int t = 0; t < threads; t += size) invoke(job, t);
  return true;
}

void ThreadTeam::run_region(int threads, Invoke invoke, const void* job) {
  if (in_job) {
    for (int t = 0; t < threads; ++t) invoke(job, t);
    return;
  }
  std::exception_ptr error;
#pragma omp parallel num_threads(threads)
  {
    const int self = omp_get_thread_num();
    const int size = omp_get_num_threads();  // fewer than asked when nested or limited
    in_job = true;
    if (self == 0) {
      try {
        for (int t = 0; t < threads; t += size) invoke(job, t);
      } catch (...) {
        error = std::current_exception();
      }
    } else {
      for (int t = self; t < threads; t += size) invoke(job, t);
    }
    in_job = false;
  }
  if (error) std::rethrow_exception(error);
}

void ThreadTeam::post() {
  // Sequentially consistent with the sleepers' count (await_epoch): either a thread about to
  // sleep sees the new epoch, or this sees it counted and wakes it.
  epoch_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) epoch_.notify_all();
}

void ThreadTeam::wait_for_workers() {
  // Spin: the other threads normally finish within a few microseconds of the caller. Past
  // kYieldAfter, yield every 64 looks.
  using Clock = std::chrono::steady_clock;
  const Clock::time_point yield_from = Clock::now() + kYieldAfter;
  for (unsigned k = 1; remaining_.load(std::memory_order_acquire) > 0; ++k) {
    if (k % 64 == 0 && Clock::now() >= yield_from)
      std::this_thread::yield();
    else
      cpu_relax();
  }
}

std::uint32_t ThreadTeam::await_epoch(std::uint32_t seen) {
  using Clock = std::chrono::steady_clock;
  std::uint32_t now = epoch_.load(std::memory_order_acquire);
  if (now != seen) return now;
  const Clock::time_point start = Clock::now();
  const Clock::time_point until = start + std::chrono::nanoseconds(spin_ns_.load());
  const Clock::time_point yield_from = start + kYieldAfter;
  for (unsigned k = 1;; ++k) {
    cpu_relax();
    now = epoch_.load(std::memory_order_acquire);
    if (now != seen) return now;
    // The clock is read once every 64 looks (a few microseconds).
    if (k % 64 != 0) continue;
    const Clock::time_point time = Clock::now();
    if (time >= until) break;
    if (time >= yield_from) std::this_thread::yield();
  }
  sleepers_.fetch_add(1, std::memory_order_seq_cst);
  sleeps_.fetch_add(1, std::memory_order_relaxed);
  while ((now = epoch_.load(std::memory_order_seq_cst)) == seen)
    epoch_.wait(seen, std::memory_order_seq_cst);
  sleepers_.fetch_sub(1, std::memory_order_relaxed);
  return now;
}

void ThreadTeam::serve(int self, int size, std::uint32_t seen) {
  in_job = true;  // whatever this thread runs is a job: a run() inside it runs inline
  for (;;) {
    seen = await_epoch(seen);
    if (quit_) break;
    for (int t = self; t < job_threads_; t += size) invoke_(job_, t);
    remaining_.fetch_sub(1, std::memory_order_release);
  }
  in_job = false;
}

}  // namespace shearcell
