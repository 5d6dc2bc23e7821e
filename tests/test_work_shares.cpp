// WorkShares hands out every unit exactly once: with threads racing for the same shares, with
// empty and uneven shares, and with a team smaller than the shares it was reset for.
#include "src/engine/work_shares.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <cstddef>
#include <vector>

namespace shearcell {
namespace {

/// Runs `units` units over `team` threads with shares cut at `cuts` (threads + 1 values); returns
/// how often each unit ran and, through `stolen`, how many runs a thread took from another share.
std::vector<int> run_units(const std::vector<std::size_t>& cuts, int team, int repeats_per_unit,
                           std::size_t* stolen = nullptr) {
  WorkShares shares;
  const int threads = static_cast<int>(cuts.size()) - 1;
  shares.reset(threads, [&](int k) { return cuts[k]; });
  const std::size_t units = cuts.back();
  std::vector<std::atomic<int>> count(units);
  std::atomic<std::size_t> foreign{0};
#pragma omp parallel num_threads(team)
  {
    const int t = omp_get_thread_num();
    std::size_t first = 0, last = 0;
    while (shares.next(t, first, last)) {
      EXPECT_LT(first, last);
      EXPECT_LE(last, units);
      const bool own = t < threads && first >= cuts[t] && last <= cuts[t + 1];
      if (!own) foreign.fetch_add(1);
      for (std::size_t u = first; u < last; ++u) {
        count[u].fetch_add(1);
        // Some work, uneven between threads, so that shares finish at different times.
        volatile double x = 0;
        for (int k = 0; k < repeats_per_unit * (t + 1); ++k) x = x + 1.0;
      }
    }
  }
  if (stolen != nullptr) *stolen = foreign.load();
  std::vector<int> result(units);
  for (std::size_t u = 0; u < units; ++u) result[u] = count[u].load();
  return result;
}

TEST(WorkShares, EveryUnitRunsOnceWhateverTheTeam) {
  for (int team : {1, 2, 3, 6}) {
    for (int repeat = 0; repeat < 50; ++repeat) {
      const auto counts = run_units({0, 10, 10, 57, 58, 200}, team, 200);
      for (std::size_t u = 0; u < counts.size(); ++u)
        ASSERT_EQ(counts[u], 1) << "unit " << u << ", team of " << team;
    }
  }
}

TEST(WorkShares, AnIdleThreadTakesWorkFromAnotherShare) {
  // Thread 0's share is empty: whatever it runs, it took from thread 1's share.
  std::size_t stolen = 0;
  for (int repeat = 0; repeat < 20 && stolen == 0; ++repeat) {
    const auto counts = run_units({0, 0, 64}, 2, 20000, &stolen);
    for (std::size_t u = 0; u < counts.size(); ++u) ASSERT_EQ(counts[u], 1) << "unit " << u;
  }
  EXPECT_GT(stolen, 0u) << "thread 0 never took a unit from thread 1's share";
}

TEST(WorkShares, NoUnitsIsNoWork) {
  WorkShares shares;
  shares.reset(2, [](int) { return std::size_t{0}; });
  std::size_t first = 7, last = 9;
  EXPECT_FALSE(shares.next(0, first, last));
  EXPECT_FALSE(shares.next(1, first, last));
}

}  // namespace
}  // namespace shearcell
