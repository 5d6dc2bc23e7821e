// NearPairCells: the pairs it hands over against every pair of a brute-force loop, in sheared
// cells of several shapes and offsets (the row above seen through the offset, columns wrapping at
// both ends, the fewest cells allowed), split into ranges of grains as the threads split them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "src/analysis/near_pairs.h"

namespace shearcell {
namespace {

struct Points {
  std::vector<double> x, y;
};

Points uniform_points(std::size_t n, const LeesEdwardsBox& box, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, box.length), uy(0.0, box.height);
  Points p;
  for (std::size_t i = 0; i < n; ++i) {
    p.x.push_back(ux(rng));
    p.y.push_back(uy(rng));
  }
  return p;
}

// A pair is named by its two positions (the cell list hands over copies, not indices); the key
// orders the two ends so that (a, b) and (b, a) are one pair.
using End = std::pair<double, double>;
using PairKey = std::pair<End, End>;
PairKey key_of(double xa, double ya, double xb, double yb) {
  End a{xa, ya}, b{xb, yb};
  return a < b ? PairKey{a, b} : PairKey{b, a};
}

double squared_distance(const LeesEdwardsBox& box, double xa, double ya, double xb, double yb) {
  const PairSeparation s = separation(box, xa, ya, xb, yb);
  return s.dx * s.dx + s.dy * s.dy;
}

// What the cell list handed over against a brute-force loop: pairs closer than `range` it
// missed, pairs it handed over more than once (in any range split), batches longer than kBatch,
// and the pairs closer than `range` there are.
struct HandOverCheck {
  std::size_t missed = 0, repeated = 0, oversized_batches = 0, near = 0;
};

HandOverCheck check_hand_over(const Points& p, const LeesEdwardsBox& box, double range,
                              std::size_t split) {
  HandOverCheck check;
  NearPairCells cells;
  if (!cells.build(p.x, p.y, box, range)) {
    check.missed = p.x.size() * p.x.size();  // a refused build hands nothing over
    return check;
  }
  std::map<PairKey, int> handed;
  for (std::size_t begin = 0; begin < cells.size(); begin += split) {
    cells.count(begin, begin + split, box,
                [&](double xi, double yi, const double* xj, const double* yj, std::size_t count) {
                  check.oversized_batches += count > NearPairCells::kBatch ? 1 : 0;
                  for (std::size_t k = 0; k < count; ++k) ++handed[key_of(xi, yi, xj[k], yj[k])];
                });
  }
  for (const auto& entry : handed) check.repeated += entry.second > 1 ? 1 : 0;
  for (std::size_t a = 0; a < p.x.size(); ++a) {
    for (std::size_t b = a + 1; b < p.x.size(); ++b) {
      if (squared_distance(box, p.x[a], p.y[a], p.x[b], p.y[b]) >= range * range) continue;
      ++check.near;
      check.missed += handed.count(key_of(p.x[a], p.y[a], p.x[b], p.y[b])) == 1 ? 0 : 1;
    }
  }
  return check;
}

TEST(NearPairCells, EveryNearPairOnceInAShearedCell) {
  for (const double offset : {0.0, 0.37, 7.5, 12.999, 19.2}) {
    SCOPED_TRACE(offset);
    const LeesEdwardsBox box{20.0, 24.0, offset, 0.1};
    const HandOverCheck check = check_hand_over(uniform_points(600, box, 11), box, 6.0, 600);
    EXPECT_EQ(check.missed, 0u);
    EXPECT_EQ(check.repeated, 0u);
    EXPECT_EQ(check.oversized_batches, 0u);
    EXPECT_GT(check.near, 600u);  // the scene has near pairs to miss
  }
}

TEST(NearPairCells, EveryNearPairOnceWithTheFewestCellsAndUnevenCells) {
  // Five by five cells (wider than half the range): runs touch every column of a row, and the two
  // rows above a grain in the top rows wrap to the bottom ones.
  const LeesEdwardsBox narrow{15.5, 15.2, 4.1, 0.1};
  const HandOverCheck few = check_hand_over(uniform_points(500, narrow, 3), narrow, 6.0, 500);
  EXPECT_EQ(few.missed, 0u);
  EXPECT_EQ(few.repeated, 0u);
  EXPECT_EQ(few.oversized_batches, 0u);
  EXPECT_GT(few.near, 500u);
  // Many thin rows and wide columns.
  const LeesEdwardsBox tall{31.0, 57.0, 20.4, 0.1};
  const HandOverCheck thin = check_hand_over(uniform_points(900, tall, 5), tall, 2.5, 900);
  EXPECT_EQ(thin.missed, 0u);
  EXPECT_EQ(thin.repeated, 0u);
  EXPECT_EQ(thin.oversized_batches, 0u);
  EXPECT_GT(thin.near, 900u);
}

TEST(NearPairCells, RangesOfGrainsTogetherHandOverEveryPairOnce) {
  const LeesEdwardsBox box{40.0, 30.0, 13.3, 0.1};
  const Points p = uniform_points(1500, box, 7);
  for (const std::size_t split : {1u, 7u, 256u, 1000u}) {
    SCOPED_TRACE(split);
    const HandOverCheck check = check_hand_over(p, box, 3.0, split);
    EXPECT_EQ(check.missed, 0u);
    EXPECT_EQ(check.repeated, 0u);
    EXPECT_EQ(check.oversized_batches, 0u);
    EXPECT_GT(check.near, p.x.size());
  }
}

TEST(NearPairCells, RefusesCellsOfFewerThanFiveHalfRangeSides) {
  NearPairCells cells;
  const LeesEdwardsBox box{20.0, 9.0, 0.0, 0.1};
  const Points p = uniform_points(50, box, 1);
  EXPECT_FALSE(cells.build(p.x, p.y, box, 4.0));  // 9 / 2 < 5 rows
  EXPECT_FALSE(cells.build(p.x, p.y, box, 0.0));
  EXPECT_TRUE(cells.build(p.x, p.y, box, 3.6));  // 9 / 1.8: 5 rows
  const LeesEdwardsBox narrow{9.0, 20.0, 0.0, 0.1};
  EXPECT_FALSE(cells.build(p.x, p.y, narrow, 4.0));  // 9 / 2 < 5 columns
}

}  // namespace
}  // namespace shearcell
