// ThreadTeam runs every index of a job exactly once and returns only when all have run: inside a
// hold on the threads of the hold's one OpenMP region, outside a hold on a region of the job's
// own, on the caller for one thread and for a job inside a job. Exceptions from the hold's body
// and from a job's index 0 leave on the caller; waiting threads sleep once their spin is over.
#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "src/engine/thread_team.h"

namespace shearcell {
namespace {

struct JobRecord {
  std::vector<int> runs;
  std::vector<std::thread::id> ran_on;
  std::vector<int> omp_thread;  ///< omp_get_thread_num() where each index ran
};

/// Runs one job of `threads` on `team` and records where each index ran.
JobRecord run_recorded(ThreadTeam& team, int threads) {
  std::vector<std::atomic<int>> runs(static_cast<std::size_t>(threads));
  JobRecord r;
  r.ran_on.resize(static_cast<std::size_t>(threads));
  r.omp_thread.resize(static_cast<std::size_t>(threads));
  team.run(threads, [&](int t) {
    runs[static_cast<std::size_t>(t)].fetch_add(1);
    r.ran_on[static_cast<std::size_t>(t)] = std::this_thread::get_id();
    r.omp_thread[static_cast<std::size_t>(t)] = omp_get_thread_num();
  });
  for (const auto& n : runs) r.runs.push_back(n.load());
  return r;
}

/// Each index ran once, index 0 on the caller and every index on a thread of its own.
void expect_each_index_once_on_its_own_thread(const JobRecord& r) {
  for (std::size_t t = 0; t < r.runs.size(); ++t) ASSERT_EQ(r.runs[t], 1) << t;
  EXPECT_EQ(r.ran_on[0], std::this_thread::get_id());
  EXPECT_EQ(std::set<std::thread::id>(r.ran_on.begin(), r.ran_on.end()).size(), r.runs.size());
}

TEST(ThreadTeam, InsideAHoldJobsRunOnTheThreadsOfItsOneRegion) {
  ThreadTeam team;
  for (int threads : {2, 3}) {
    int jobs = 0;
    std::vector<std::thread::id> first;
    team.hold(threads, [&] {
      EXPECT_EQ(team.held_threads(), threads);
      EXPECT_EQ(team.threads(), threads);
      for (int repeat = 0; repeat < 500; ++repeat) {
        const JobRecord r = run_recorded(team, threads);
        ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(r));
        for (int t = 0; t < threads; ++t) ASSERT_EQ(r.omp_thread[static_cast<std::size_t>(t)], t);
        // The same threads for every job: the hold's region, not one opened per job.
        if (first.empty()) first = r.ran_on;
        ASSERT_EQ(r.ran_on, first) << repeat;
        ++jobs;
      }
    });
    EXPECT_EQ(jobs, 500);
    EXPECT_EQ(team.held_threads(), 0);
  }
}

TEST(ThreadTeam, InsideAHoldAJobOfMoreOrFewerIndicesThanThreadsRunsEachOnce) {
  ThreadTeam team;
  team.hold(2, [&] {
    for (int threads : {5, 2, 3, 7}) {
      const JobRecord r = run_recorded(team, threads);
      for (int t = 0; t < threads; ++t) {
        ASSERT_EQ(r.runs[static_cast<std::size_t>(t)], 1) << t << " of " << threads;
        EXPECT_EQ(r.omp_thread[static_cast<std::size_t>(t)], t % 2);  // index t on thread t mod 2
      }
    }
  });
}

TEST(ThreadTeam, InsideAHoldReturnsOnlyWhenEveryIndexIsDone) {
  ThreadTeam team;
  std::vector<double> out(3 * 4096);
  team.hold(3, [&] {
    for (int repeat = 0; repeat < 200; ++repeat) {
      team.run(3, [&](int t) {
        // Uneven work: the last index takes longest, so an early return would miss its writes.
        for (std::size_t k = 0; k < 4096; ++k)
          out[4096 * static_cast<std::size_t>(t) + k] = repeat + 1.0 / (1.0 + t + k * (t + 1));
      });
      for (std::size_t k = 0; k < out.size(); ++k)
        ASSERT_EQ(out[k], repeat + 1.0 / (1.0 + k / 4096 + (k % 4096) * (k / 4096 + 1))) << k;
    }
  });
}

TEST(ThreadTeam, OutsideAHoldAJobOpensARegionOfItsOwn) {
  ThreadTeam team;
  EXPECT_EQ(team.held_threads(), 0);
  EXPECT_EQ(team.threads(), omp_get_max_threads());
  for (int threads : {2, 3, 4})
    for (int repeat = 0; repeat < 20; ++repeat) {
      const JobRecord r = run_recorded(team, threads);
      ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(r));
      for (int t = 0; t < threads; ++t) ASSERT_EQ(r.omp_thread[static_cast<std::size_t>(t)], t);
    }
}

TEST(ThreadTeam, SplitsARangeIntoContiguousSharesInOrder) {
  ThreadTeam team;
  for (bool held : {false, true})
    for (std::size_t n : {0u, 1u, 2u, 3u, 1000u, 1001u}) {
      std::vector<std::atomic<int>> covered(n);
      std::vector<std::size_t> first(3), last(3);
      const auto split = [&] {
        team.run_split(3, n, [&](int t, std::size_t lo, std::size_t hi) {
          first[static_cast<std::size_t>(t)] = lo;
          last[static_cast<std::size_t>(t)] = hi;
          for (std::size_t k = lo; k < hi; ++k) covered[k].fetch_add(1);
        });
      };
      if (held)
        team.hold(3, split);
      else
        split();
      EXPECT_EQ(first[0], 0u);
      EXPECT_EQ(last[0], first[1]);
      EXPECT_EQ(last[1], first[2]);
      EXPECT_EQ(last[2], n);
      for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(covered[k].load(), 1) << k << " of " << n;
    }
}

TEST(ThreadTeam, OneThreadRunsOnTheCallerWithoutARegion) {
  ThreadTeam team;
  bool body_ran = false;
  team.hold(1, [&] {
    body_ran = true;
    EXPECT_EQ(team.held_threads(), 0);
    EXPECT_FALSE(omp_in_parallel());
    const JobRecord r = run_recorded(team, 1);
    EXPECT_EQ(r.runs, std::vector<int>{1});
    EXPECT_EQ(r.ran_on[0], std::this_thread::get_id());
  });
  EXPECT_TRUE(body_ran);
  bool in_region = true;
  team.run(1, [&](int) { in_region = omp_in_parallel(); });
  EXPECT_FALSE(in_region);
}

TEST(ThreadTeam, ANestedRunRunsOnTheCallingThread) {
  ThreadTeam team;
  for (bool held : {false, true}) {
    std::vector<std::atomic<int>> inner(2 * 3);
    std::atomic<int> elsewhere{0};
    const auto nested = [&] {
      team.run(2, [&](int outer) {
        const std::thread::id self = std::this_thread::get_id();
        team.run(3, [&](int t) {
          inner[static_cast<std::size_t>(3 * outer + t)].fetch_add(1);
          if (std::this_thread::get_id() != self) elsewhere.fetch_add(1);
        });
      });
    };
    if (held)
      team.hold(2, nested);
    else
      nested();
    for (std::size_t k = 0; k < inner.size(); ++k) EXPECT_EQ(inner[k].load(), 1) << k;
    EXPECT_EQ(elsewhere.load(), 0);
  }
}

TEST(ThreadTeam, AHoldInsideAHoldRunsItsBodyInTheOuterOne) {
  ThreadTeam team;
  team.hold(2, [&] {
    int inner_ran = 0;
    team.hold(3, [&] {
      ++inner_ran;
      EXPECT_EQ(team.held_threads(), 2);  // still the outer region
      ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 2)));
    });
    EXPECT_EQ(inner_ran, 1);
  });
}

TEST(ThreadTeam, AnExceptionFromTheBodyLeavesTheHoldAfterItsRegionClosed) {
  ThreadTeam team;
  std::atomic<int> jobs_done{0};
  EXPECT_THROW(team.hold(2,
                         [&] {
                           team.run(2, [&](int) { jobs_done.fetch_add(1); });
                           throw std::runtime_error("body");
                         }),
               std::runtime_error);
  EXPECT_EQ(jobs_done.load(), 2);
  EXPECT_EQ(team.held_threads(), 0);
  EXPECT_FALSE(omp_in_parallel());
  // The team can be held again, and its threads take jobs.
  team.hold(2, [&] {
    EXPECT_EQ(team.held_threads(), 2);
    ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 2)));
  });
}

TEST(ThreadTeam, AnExceptionFromTheCallersIndexLeavesOnceTheOthersAreDone) {
  ThreadTeam team;
  for (bool held : {false, true}) {
    std::vector<int> written(3, 0);
    const auto throwing = [&] {
      EXPECT_THROW(team.run(3,
                            [&](int t) {
                              if (t == 0) throw std::runtime_error("index 0");
                              std::this_thread::sleep_for(std::chrono::milliseconds(20));
                              written[static_cast<std::size_t>(t)] = 1;
                            }),
                   std::runtime_error);
      EXPECT_EQ(written, (std::vector<int>{0, 1, 1}));
      // And the threads take the next job.
      ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 3)));
    };
    if (held)
      team.hold(3, throwing);
    else
      throwing();
  }
}

TEST(ThreadTeam, AThreadFindingTheTeamHeldElsewhereStillGetsItsJobsDone) {
  ThreadTeam team;
  std::atomic<bool> holding{false}, release{false};
  std::thread holder([&] {
    team.hold(2, [&] {
      holding = true;
      while (!release) team.run(2, [](int) {});
    });
  });
  while (!holding) std::this_thread::yield();
  long total = 0;
  team.hold(2, [&] {
    EXPECT_EQ(team.held_threads(), 0);  // not this thread's hold
    for (int repeat = 0; repeat < 200; ++repeat) {
      std::atomic<int> done{0};
      team.run(2, [&](int) { done.fetch_add(1); });
      ASSERT_EQ(done.load(), 2);
      ++total;
    }
  });
  release = true;
  holder.join();
  EXPECT_EQ(total, 200);
}

TEST(ThreadTeam, WaitingThreadsSleepWhenTheirSpinIsOverAndWakeForTheNextJob) {
  ThreadTeam team;
  team.set_spin_time(std::chrono::microseconds(100));
  team.hold(3, [&] {
    ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 3)));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (team.sleeps() < 2 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    // Both waiting threads (one that entered the region late may have slept before its first
    // job too).
    EXPECT_GE(team.sleeps(), 2);
    // Every job wakes both (or finds one still spinning), and both fall asleep again after it:
    // two more sleeps per job, however long a loaded machine takes to let them doze off.
    for (int repeat = 0; repeat < 20; ++repeat) {
      const std::int64_t before = team.sleeps();
      ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 3)));
      const auto by = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (team.sleeps() < before + 2 && std::chrono::steady_clock::now() < by)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      ASSERT_GE(team.sleeps(), before + 2) << "job " << repeat;
    }
  });
}

TEST(ThreadTeam, WaitingThreadsSpinThroughShortGapsWithoutSleeping) {
  ThreadTeam team;
  team.set_spin_time(std::chrono::seconds(60));
  team.hold(2, [&] {
    ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 2)));
    const std::int64_t asleep = team.sleeps();  // 0, or 1 if the thread slept before its first job
    for (int repeat = 0; repeat < 20; ++repeat) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      ASSERT_NO_FATAL_FAILURE(expect_each_index_once_on_its_own_thread(run_recorded(team, 2)));
    }
    EXPECT_EQ(team.sleeps(), asleep);
  });
}

TEST(ThreadTeam, APassiveWaitPolicyMeansNoSpin) {
  const char* before = std::getenv("OMP_WAIT_POLICY");
  const std::string saved = before ? before : "";
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  const ThreadTeam passive;
  setenv("OMP_WAIT_POLICY", "active", 1);
  const ThreadTeam active;
  if (before)
    setenv("OMP_WAIT_POLICY", saved.c_str(), 1);
  else
    unsetenv("OMP_WAIT_POLICY");
  EXPECT_EQ(passive.spin_time().count(), 0);
  EXPECT_GT(active.spin_time().count(), 0);
}

}  // namespace
}  // namespace shearcell
