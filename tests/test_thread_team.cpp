// ThreadTeam runs every index of a job exactly once and returns only when all have run: on its
// workers, on the caller when nested or when another caller holds the team, after its workers
// slept and after it changed size; its workers go to sleep when their spin time is up or when
// parked, and wake for the next job.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "src/engine/thread_team.h"

namespace shearcell {
namespace {

/// Runs one job of `threads` on `team`; checks that each index ran once, index 0 on the caller
/// and the others each on a thread of its own.
void expect_each_index_once(ThreadTeam& team, int threads) {
  std::vector<std::atomic<int>> runs(static_cast<std::size_t>(threads));
  std::vector<std::thread::id> ran_on(static_cast<std::size_t>(threads));
  team.run(threads, [&](int t) {
    runs[static_cast<std::size_t>(t)].fetch_add(1);
    ran_on[static_cast<std::size_t>(t)] = std::this_thread::get_id();
  });
  for (int t = 0; t < threads; ++t) ASSERT_EQ(runs[static_cast<std::size_t>(t)].load(), 1) << t;
  EXPECT_EQ(ran_on[0], std::this_thread::get_id());
  EXPECT_EQ(std::set<std::thread::id>(ran_on.begin(), ran_on.end()).size(),
            static_cast<std::size_t>(threads));
}

TEST(ThreadTeam, RunsEveryIndexOnceOnThreadsOfItsOwn) {
  ThreadTeam team;
  for (int threads : {1, 2, 3, 4, 2, 1, 3})
    for (int repeat = 0; repeat < 500; ++repeat) {
      ASSERT_NO_FATAL_FAILURE(expect_each_index_once(team, threads));
      if (threads > 1) {
        ASSERT_EQ(team.workers(), threads - 1);
      }
    }
}

TEST(ThreadTeam, ReturnsOnlyWhenEveryIndexIsDone) {
  ThreadTeam team;
  std::vector<double> out(4 * 4096);
  for (int repeat = 0; repeat < 200; ++repeat) {
    team.run(4, [&](int t) {
      // Uneven work: the last index takes longest, so an early return would miss its writes.
      for (std::size_t k = 0; k < 4096; ++k)
        out[4096 * static_cast<std::size_t>(t) + k] = repeat + 1.0 / (1.0 + t + k * (t + 1));
    });
    for (std::size_t k = 0; k < out.size(); ++k)
      ASSERT_EQ(out[k], repeat + 1.0 / (1.0 + k / 4096 + (k % 4096) * (k / 4096 + 1))) << k;
  }
}

TEST(ThreadTeam, SplitsARangeIntoContiguousSharesInOrder) {
  ThreadTeam team;
  for (std::size_t n : {0u, 1u, 2u, 3u, 1000u, 1001u}) {
    std::vector<std::atomic<int>> covered(n);
    std::vector<std::size_t> first(3), last(3);
    team.run_split(3, n, [&](int t, std::size_t lo, std::size_t hi) {
      first[static_cast<std::size_t>(t)] = lo;
      last[static_cast<std::size_t>(t)] = hi;
      for (std::size_t k = lo; k < hi; ++k) covered[k].fetch_add(1);
    });
    EXPECT_EQ(first[0], 0u);
    EXPECT_EQ(last[0], first[1]);
    EXPECT_EQ(last[1], first[2]);
    EXPECT_EQ(last[2], n);
    for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(covered[k].load(), 1) << k << " of " << n;
  }
}

TEST(ThreadTeam, ANestedRunRunsOnTheCallingThread) {
  ThreadTeam team;
  std::vector<std::atomic<int>> inner(2 * 3);
  std::atomic<int> elsewhere{0};
  team.run(2, [&](int outer) {
    const std::thread::id self = std::this_thread::get_id();
    team.run(3, [&](int t) {
      inner[static_cast<std::size_t>(3 * outer + t)].fetch_add(1);
      if (std::this_thread::get_id() != self) elsewhere.fetch_add(1);
    });
  });
  for (std::size_t k = 0; k < inner.size(); ++k) EXPECT_EQ(inner[k].load(), 1) << k;
  EXPECT_EQ(elsewhere.load(), 0);
  EXPECT_EQ(team.workers(), 1);  // the nested runs did not resize the team under its own job
}

TEST(ThreadTeam, AnExceptionFromTheCallersIndexLeavesOnceTheOthersAreDone) {
  ThreadTeam team;
  std::vector<int> written(3, 0);
  EXPECT_THROW(team.run(3,
                        [&](int t) {
                          if (t == 0) throw std::runtime_error("index 0");
                          std::this_thread::sleep_for(std::chrono::milliseconds(20));
                          written[static_cast<std::size_t>(t)] = 1;
                        }),
               std::runtime_error);
  EXPECT_EQ(written, (std::vector<int>{0, 1, 1}));
  ASSERT_NO_FATAL_FAILURE(expect_each_index_once(team, 3));  // and the team takes the next job
}

TEST(ThreadTeam, CallersRacingForTheTeamAllGetTheirJobsDone) {
  ThreadTeam team;
  std::atomic<long> total{0};
  auto caller = [&] {
    for (int repeat = 0; repeat < 2000; ++repeat) {
      std::atomic<int> done{0};
      team.run(2, [&](int) { done.fetch_add(1); });
      if (done.load() != 2) std::abort();  // gtest assertions are not for other threads
      total.fetch_add(1);
    }
  };
  std::thread a(caller), b(caller);
  a.join();
  b.join();
  EXPECT_EQ(total.load(), 4000);
}

TEST(ThreadTeam, WorkersSleepWhenTheirSpinIsOverAndWakeForTheNextJob) {
  ThreadTeam team;
  team.set_spin_time(std::chrono::microseconds(100));
  ASSERT_NO_FATAL_FAILURE(expect_each_index_once(team, 3));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (team.sleeps() < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  // Both workers (a worker started before its first job was posted may have slept before it too).
  const std::int64_t asleep = team.sleeps();
  EXPECT_GE(asleep, 2);
  for (int repeat = 0; repeat < 20; ++repeat) {
    ASSERT_NO_FATAL_FAILURE(expect_each_index_once(team, 3));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // asleep again before the next
  }
  // Each job found them asleep (a loaded machine may not have let every worker doze off yet).
  EXPECT_GE(team.sleeps() - asleep, 20);
}

TEST(ThreadTeam, ParkedWorkersSleepAtOnceThoughTheirSpinTimeIsLong) {
  ThreadTeam team;
  team.set_spin_time(std::chrono::seconds(60));
  ASSERT_NO_FATAL_FAILURE(expect_each_index_once(team, 2));
  const std::int64_t asleep = team.sleeps();  // 0, or 1 if the worker slept before its first job
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(team.sleeps(), asleep);  // still spinning
  team.park();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (team.sleeps() == asleep && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(team.sleeps(), asleep + 1);
  ASSERT_NO_FATAL_FAILURE(expect_each_index_once(team, 2));  // and it wakes for the next job
}

}  // namespace
}  // namespace shearcell
