// WorkShares hands out every unit exactly once: with threads racing for the same shares, with
// empty and uneven shares, and with a team smaller or larger than the shares it was reset for;
// and its claims are the documented ones (owner: halves from the front; others: one unit from
// the back; a thread alone: everything at once).
#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <cstddef>
#include <vector>

#include "src/engine/work_shares.h"

namespace shearcell {
namespace {

/// Runs `units` units over `team` threads with shares cut at `cuts` (threads + 1 values); returns
/// how often each unit ran.
std::vector<int> run_units(const std::vector<std::size_t>& cuts, int team, int repeats_per_unit) {
  WorkShares shares;
  const int threads = static_cast<int>(cuts.size()) - 1;
  shares.reset(threads, [&](int k) { return cuts[k]; });
  const std::size_t units = cuts.back();
  std::vector<std::atomic<int>> count(units);
#pragma omp parallel num_threads(team)
  {
    const int t = omp_get_thread_num();
    std::size_t first = 0, last = 0;
    while (shares.next(t, first, last)) {
      EXPECT_LT(first, last);
      EXPECT_LE(last, units);
      for (std::size_t u = first; u < last; ++u) {
        count[u].fetch_add(1);
        // Some work, uneven between threads, so that shares finish at different times.
        volatile double x = 0;
        for (int k = 0; k < repeats_per_unit * (t + 1); ++k) x = x + 1.0;
      }
    }
  }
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

// The claims themselves, called from one thread so that the order is fixed: the owner takes half
// of what is left from the front, the others one unit from the back.
TEST(WorkShares, OwnersTakeHalvesFromTheFrontOthersSingleUnitsFromTheBack) {
  WorkShares shares;
  const std::size_t cuts[] = {0, 0, 64};  // thread 0 owns nothing, thread 1 all 64 units
  shares.reset(2, [&](int k) { return cuts[k]; });
  std::size_t first = 0, last = 0;
  ASSERT_TRUE(shares.next(0, first, last));
  EXPECT_EQ(first, 63u);
  EXPECT_EQ(last, 64u);
  ASSERT_TRUE(shares.next(1, first, last));
  EXPECT_EQ(first, 0u);
  EXPECT_EQ(last, 31u);  // half of the 63 left
  ASSERT_TRUE(shares.next(0, first, last));
  EXPECT_EQ(first, 62u);
  ASSERT_TRUE(shares.next(1, first, last));
  EXPECT_EQ(first, 31u);
  EXPECT_EQ(last, 46u);
  std::vector<int> taken(64, 0);
  for (std::size_t u = 0; u < 46; ++u) taken[u] = 1;  // taken above, with 62 and 63
  taken[62] = taken[63] = 1;
  for (int t = 0; shares.next(t % 2, first, last); ++t)
    for (std::size_t u = first; u < last; ++u) ++taken[u];
  for (std::size_t u = 0; u < 64; ++u) EXPECT_EQ(taken[u], 1) << "unit " << u;
}

TEST(WorkShares, AThreadAloneTakesItsShareInOneRun) {
  WorkShares shares;
  shares.reset(1, [](int k) { return std::size_t{k == 0 ? 0u : 57u}; });
  std::size_t first = 0, last = 0;
  ASSERT_TRUE(shares.next(0, first, last));
  EXPECT_EQ(first, 0u);
  EXPECT_EQ(last, 57u);
  EXPECT_FALSE(shares.next(0, first, last));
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
