// The Verlet list under shear: no touching pair is ever missing (a brute-force check every step
// over many strains, including image pairs across the boundary), and contact history survives
// rebuilds, re-sorting and boundary crossings.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "engine_fixtures.h"

namespace shearcell {
namespace {

std::set<std::pair<std::int64_t, std::int64_t>> listed_pairs(const Simulation& sim) {
  std::set<std::pair<std::int64_t, std::int64_t>> s;
  for (std::size_t p = 0; p < sim.list.pairs(); ++p) {
    const std::int64_t a = sim.grains.id[sim.list.pair_i[p]], b = sim.grains.id[sim.list.pair_j[p]];
    s.insert({std::min(a, b), std::max(a, b)});
  }
  return s;
}

TEST(NeighborList, NoTouchingPairIsMissingUnderLongShear) {
  Simulation sim;
  // A small dense cell sheared fast at constant volume: large affine drift per rebuild, many
  // boundary crossings and a growing offset.
  testing::dense_packing(sim, 150, 1.0, 0.82, true, 3, 0.5);
  const double dt = sim.parameters().dt;
  const auto steps = static_cast<int>(4.0 / (0.5 * dt));  // 4 strains
  std::int64_t checked = 0, image_pairs = 0;
  for (int k = 0; k < steps; ++k) {
    sim.advance();
    const auto listed = listed_pairs(sim);
    const auto& g = sim.grains;
    for (std::size_t i = 0; i < g.size(); ++i)
      for (std::size_t j = i + 1; j < g.size(); ++j) {
        const PairSeparation s = separation(sim.box, g.x[i], g.y[i], g.x[j], g.y[j]);
        const double reach = g.radius[i] + g.radius[j];
        if (s.dx * s.dx + s.dy * s.dy >= reach * reach) continue;
        ++checked;
        image_pairs += s.image != 0;
        const std::pair<std::int64_t, std::int64_t> key{std::min(g.id[i], g.id[j]),
                                                        std::max(g.id[i], g.id[j])};
        ASSERT_TRUE(listed.count(key)) << "touching pair " << key.first << "-" << key.second
                                       << " missing from the list at step " << k;
      }
  }
  EXPECT_GT(checked, 100000);
  EXPECT_GT(image_pairs, 1000) << "the test must exercise pairs across the boundary";
  EXPECT_GT(sim.crossings, 20);
  EXPECT_GT(sim.list.builds, 20);
  // The affine skin test keeps rebuilds rare: far fewer than one per 10 steps at this rate.
  EXPECT_LT(sim.list.builds, steps / 10);
}

TEST(NeighborList, HistorySurvivesRebuildAndResort) {
  Simulation sim;
  testing::dense_packing(sim, 300, 1.0, 0.84, true, 11, 0.1);
  for (int k = 0; k < 300; ++k) sim.advance();
  const auto before = testing::pair_records(sim);
  std::size_t loaded = 0;
  for (const auto& [ids, r] : before) loaded += r.spring != 0.0;
  ASSERT_GT(loaded, 100u);
  // Rebuild with a re-sort (slots change): every spring must come back by id, exactly. (A test
  // may call build() between steps since it inspects only the springs.)
  const auto springs_by_id = before;
  sim.list.build(sim.grains, sim.box, sim.parameters().law, true);
  const auto after = testing::pair_records(sim);
  for (const auto& [ids, r] : springs_by_id) {
    if (r.spring == 0.0) continue;
    const auto it = after.find(ids);
    ASSERT_NE(it, after.end());
    EXPECT_EQ(it->second.spring, r.spring);
  }
}

TEST(NeighborList, AnExtraRebuildChangesNothingButRoundOff) {
  // Two copies of a sheared frictional packing; one gets extra rebuilds with re-sorting at
  // arbitrary steps. A spring lost or misplaced by a rebuild would change forces by O(k_t xi),
  // orders of magnitude above the round-off of a different summation order.
  Simulation a;
  testing::dense_packing(a, 200, 1.0, 0.84, true, 5, 0.3);
  for (int k = 0; k < 200; ++k) a.advance();
  Simulation b = a;
  const std::int64_t crossings = a.crossings;
  for (int k = 0; k < 600; ++k) {
    a.advance();
    b.advance();
    if (k % 97 == 13) b.schedule_rebuild(k % 2 == 1);
  }
  EXPECT_GT(a.crossings, crossings) << "grains should cross the boundary meanwhile";
  const auto ra = testing::pair_records(a), rb = testing::pair_records(b);
  std::size_t compared = 0;
  for (const auto& [ids, r] : ra) {
    if (r.spring == 0.0) continue;
    const auto it = rb.find(ids);
    ASSERT_NE(it, rb.end());
    EXPECT_NEAR(it->second.spring, r.spring, 1e-9);
    ++compared;
  }
  EXPECT_GT(compared, 100u);
  for (std::int64_t id = 0; id < 200; ++id) {
    const std::size_t sa = testing::slot_of(a, id), sb = testing::slot_of(b, id);
    EXPECT_NEAR(a.grains.x[sa], b.grains.x[sb], 1e-9);
    EXPECT_NEAR(a.grains.y[sa], b.grains.y[sb], 1e-9);
  }
}

// Output is written in id order (gather_in_id_order): a re-sort moves grains between slots and
// leaves every array read that way as it was.
TEST(NeighborList, ResortLeavesArraysInIdOrderUnchanged) {
  Simulation sim;
  testing::dense_packing(sim, 300, 1.0, 0.84, true, 11, 0.1);
  for (int k = 0; k < 300; ++k) sim.advance();
  const Grains& g = sim.grains;
  std::size_t moved = 0;
  for (std::size_t k = 0; k < g.size(); ++k) moved += g.id[k] != static_cast<std::int64_t>(k);
  ASSERT_GT(moved, g.size() / 2) << "the slots must be a real permutation of the ids";
  const auto in_user_units = [](double v) { return 2.5 * v; };
  std::vector<double> x, y, scaled;
  gather_in_id_order(g, g.x, x);
  gather_in_id_order(g, g.y, y);
  gather_in_id_order(g, g.radius, scaled, in_user_units);
  ASSERT_EQ(x.size(), g.size());
  for (std::size_t k = 0; k < g.size(); ++k) {
    const auto id = static_cast<std::size_t>(g.id[k]);
    EXPECT_EQ(x[id], g.x[k]);
    EXPECT_EQ(y[id], g.y[k]);
    EXPECT_EQ(scaled[id], in_user_units(g.radius[k]));
  }
  sim.list.build(sim.grains, sim.box, sim.parameters().law, true);
  std::vector<double> x_after, y_after, scaled_after;
  gather_in_id_order(g, g.x, x_after);
  gather_in_id_order(g, g.y, y_after);
  gather_in_id_order(g, g.radius, scaled_after, in_user_units);
  EXPECT_EQ(x_after, x);
  EXPECT_EQ(y_after, y);
  EXPECT_EQ(scaled_after, scaled);
}

}  // namespace
}  // namespace shearcell
