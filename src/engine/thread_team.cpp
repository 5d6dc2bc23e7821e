#include "src/engine/thread_team.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace shearcell {
namespace {

/// True on a thread while it runs a job of a team: a run() from there runs inline.
thread_local bool in_job = false;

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

}  // namespace

ThreadTeam& ThreadTeam::shared() {
  static ThreadTeam team;
  return team;
}

ThreadTeam::~ThreadTeam() {
  resize(0);
}

bool ThreadTeam::try_launch(int threads, Invoke invoke, const void* job) {
  if (in_job) return false;
  bool expected = false;
  if (!busy_.compare_exchange_strong(expected, true, std::memory_order_acquire)) return false;
  if (workers() != threads - 1) resize(threads - 1);
  invoke_ = invoke;
  job_ = job;
  remaining_.store(threads - 1, std::memory_order_relaxed);
  parked_.store(false, std::memory_order_relaxed);
  // Sequentially consistent with the sleepers' count (await_epoch): either a worker about to
  // sleep sees the new epoch, or this sees it counted and wakes it.
  epoch_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) epoch_.notify_all();
  // Also when index 0 throws: the workers run their parts on the caller's frame, which the
  // exception must not leave before they are done.
  struct Finish {
    ThreadTeam& team;
    ~Finish() {
      in_job = false;
      team.wait_for_workers();
      team.busy_.store(false, std::memory_order_release);
    }
  };
  const Finish finish{*this};
  in_job = true;
  invoke(job, 0);
  return true;
}

void ThreadTeam::wait_for_workers() {
  // Spin first: the workers normally finish within a few microseconds of the caller. Past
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

void ThreadTeam::resize(int workers) {
  // Called with no job running: the workers are spinning or asleep on the epoch.
  if (!workers_.empty()) {
    quit_ = true;
    epoch_.fetch_add(1, std::memory_order_seq_cst);
    epoch_.notify_all();
    for (std::thread& w : workers_) w.join();
    workers_.clear();
    quit_ = false;
  }
  const std::uint32_t now = epoch_.load(std::memory_order_relaxed);
  for (int t = 1; t <= workers; ++t) workers_.emplace_back([this, t, now] { work(t, now); });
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
    if (parked_.load(std::memory_order_relaxed)) break;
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

void ThreadTeam::work(int t, std::uint32_t seen) {
  in_job = true;  // whatever this thread runs is a job: a run() inside it runs inline
  for (;;) {
    seen = await_epoch(seen);
    if (quit_) return;
    invoke_(job_, t);
    remaining_.fetch_sub(1, std::memory_order_release);
  }
}

}  // namespace shearcell
