// Lees–Edwards images (after ESPResSo's tests): crossing shifts position and velocity; a pair
// straddling the boundary keeps its distance and relative velocity while one grain crosses; the
// velocity-dependent forces across the boundary equal those of the in-box mirror; a tangential
// spring survives a crossing.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine_fixtures.h"
#include "kernels/lees_edwards.h"

namespace shearcell {
namespace {

using testing::GrainSpec;

constexpr double kL = 10.0, kH = 10.0, kOffset = 3.3, kShear = 0.5;  // image velocity 5

TEST(LeesEdwards, SeparationAcrossTheTopUsesTheOffset) {
  const LeesEdwardsBox box{kL, kH, kOffset, kShear};
  // j at y = 0.5 seen from i at y = 9.8 is the copy above: (x_j + offset, y_j + H).
  const PairSeparation s = separation(box, 4.0, 9.8, 1.3, 0.5);
  EXPECT_EQ(s.image, -1);
  EXPECT_NEAR(s.dx, 1.3 + kOffset - 4.0, 1e-12);
  EXPECT_NEAR(s.dy, 0.5 + kH - 9.8, 1e-12);
  double dvx, dvy;
  relative_velocity(box, s.image, 0.1, -0.2, -5.3, 0.4, dvx, dvy);
  EXPECT_NEAR(dvx, -5.3 + 5.0 - 0.1, 1e-12);  // the image above moves 5 faster
  EXPECT_NEAR(dvy, 0.6, 1e-12);
  // And the mirror: i at the bottom sees j at the top as the copy below.
  const PairSeparation m = separation(box, 1.3, 0.5, 4.0, 9.8);
  EXPECT_EQ(m.image, 1);
  EXPECT_NEAR(m.dx, -s.dx, 1e-12);
  EXPECT_NEAR(m.dy, -s.dy, 1e-12);
  // x wraps by L.
  const PairSeparation w = separation(box, 9.9, 5.0, 0.2, 5.1);
  EXPECT_NEAR(w.dx, 0.3, 1e-12);
}

TEST(LeesEdwards, CrossingShiftsPositionAndVelocity) {
  const LeesEdwardsBox box{kL, kH, kOffset, kShear};
  double x = 5.0, y = kH + 0.1, vx = 1.0;
  EXPECT_EQ(wrap_into_cell(box, x, y, vx), 1);
  EXPECT_NEAR(x, 5.0 - kOffset, 1e-12);
  EXPECT_NEAR(y, 0.1, 1e-12);
  EXPECT_NEAR(vx, 1.0 - kShear * kH, 1e-12);
  x = 1.0, y = -0.1, vx = 1.0;
  EXPECT_EQ(wrap_into_cell(box, x, y, vx), -1);
  EXPECT_NEAR(x, 1.0 + kOffset, 1e-12);
  EXPECT_NEAR(y, kH - 0.1, 1e-12);
  EXPECT_NEAR(vx, 1.0 + kShear * kH, 1e-12);
  x = 9.0, y = 0.1, vx = 0.0;  // wrapping x after the shift
  wrap_into_cell({kL, kH, 9.5, kShear}, x, y, vx);
  EXPECT_NEAR(x, 9.0, 1e-12);
  x = 2.0, y = -0.1;
  wrap_into_cell({kL, kH, 9.5, kShear}, x, y, vx);
  EXPECT_NEAR(x, 1.5, 1e-12);
}

TEST(LeesEdwards, StraddlingPairKeepsDistanceAndRelativeVelocityWhileCrossing) {
  Simulation sim;
  // Two grains 1.5 apart (no contact) moving together up through the top boundary.
  testing::set_up(sim, {GrainSpec{4.0, 9.5, 1.0, 0.3, 1.0}, GrainSpec{4.9, 8.3, 1.0, 0.3, 1.0}},
                  {kL, kH, kOffset, kShear}, testing::default_parameters(true));
  auto measure = [&](double& r, double& dvx, double& dvy) {
    const std::size_t a = testing::slot_of(sim, 0), b = testing::slot_of(sim, 1);
    const auto& g = sim.grains;
    const PairSeparation s = separation(sim.box, g.x[a], g.y[a], g.x[b], g.y[b]);
    r = std::hypot(s.dx, s.dy);
    relative_velocity(sim.box, s.image, g.vx[a], g.vy[a], g.vx[b], g.vy[b], dvx, dvy);
  };
  double r0, dvx0, dvy0;
  measure(r0, dvx0, dvy0);
  const std::int64_t crossings_before = sim.crossings;
  for (int k = 0; k < 15000; ++k) {
    sim.advance();
    double r, dvx, dvy;
    measure(r, dvx, dvy);
    ASSERT_NEAR(r, r0, 1e-9) << "step " << k;
    ASSERT_NEAR(dvx, dvx0, 1e-12);
    ASSERT_NEAR(dvy, dvy0, 1e-12);
  }
  EXPECT_GE(sim.crossings - crossings_before, 2) << "both grains should have crossed";
}

/// A frictional pair with a sliding, rotating contact, placed in the middle of the cell (mirror)
/// or straddling the top boundary (one grain stored through its image), stepped side by side.
struct MirrorPair {
  Simulation inside, across;
  MirrorPair() {
    const auto p = testing::default_parameters(true);
    // Both drift up at 1 d/t_i, so grain i crosses within the ~60 steps the contact lasts.
    const GrainSpec i_in{4.0, 5.0, 1.0, 0.1, 1.2, 0.7};
    const GrainSpec j_in{4.6, 5.75, 1.0, -0.3, 0.9, -0.2};
    testing::set_up(inside, {i_in, j_in}, {kL, kH, kOffset, kShear}, p);
    // Same relative geometry with i just below the top: j lies above, stored through its image.
    const double shift = 9.985 - i_in.y;
    GrainSpec i_x = i_in, j_x = j_in;
    i_x.y += shift;
    j_x.y += shift - kH;    // j above the top, stored in the cell
    j_x.x -= kOffset;       // at x - offset
    j_x.vx -= kShear * kH;  // and moving gamma_dot H slower
    testing::set_up(across, {i_x, j_x}, {kL, kH, kOffset, kShear}, p);
  }
};

TEST(LeesEdwards, DashpotAndFrictionAcrossTheBoundaryEqualTheMirror) {
  MirrorPair m;
  const auto a = testing::pair_records(m.inside), b = testing::pair_records(m.across);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  const auto& fa = a.begin()->second;
  const auto& fb = b.begin()->second;
  ASSERT_GT(std::fabs(fa.ft), 1e-6) << "the test needs a tangential force";
  EXPECT_NEAR(fa.fx, fb.fx, 1e-9);
  EXPECT_NEAR(fa.fy, fb.fy, 1e-9);
  EXPECT_NEAR(fa.ft, fb.ft, 1e-9);
}

TEST(LeesEdwards, TangentialSpringSurvivesACrossing) {
  MirrorPair m;
  const std::int64_t before = m.across.crossings;
  double max_spring = 0;
  for (int k = 0; k < 400; ++k) {
    m.inside.advance();
    m.across.advance();
    const auto a = testing::pair_records(m.inside), b = testing::pair_records(m.across);
    if (a.empty() || b.empty()) {
      // The lists are rebuilt at different steps, so one may have dropped the pair already:
      // then it must have separated in the other too.
      for (const auto* r : {&a, &b})
        for (const auto& [ids, f] : *r) {
          ASSERT_EQ(f.spring, 0.0) << "step " << k;
          ASSERT_EQ(f.fx, 0.0) << "step " << k;
        }
      continue;
    }
    const auto& fa = a.begin()->second;
    const auto& fb = b.begin()->second;
    ASSERT_NEAR(fa.spring, fb.spring, 1e-9) << "step " << k;
    ASSERT_NEAR(fa.fx, fb.fx, 1e-7) << "step " << k;
    ASSERT_NEAR(fa.fy, fb.fy, 1e-7) << "step " << k;
    max_spring = std::max(max_spring, std::fabs(fa.spring));
  }
  EXPECT_GT(max_spring, 1e-6);
  EXPECT_GE(m.across.crossings - before, 1) << "a grain of the straddling pair should cross";
}

// nearest_integer is std::nearbyint except in the portable build (SSE2, no SSE4.1 rounding), where
// it is an addition trick, nearest_integer_by_shift. The trick is checked here in every build:
// ties go to even, values either side of a half integer and the largest separations a cell can hold
// round as nearbyint does, in both signs; so is nearest_integer, whichever it is in this build.
TEST(LeesEdwards, NearestIntegerRoundsAsNearbyint) {
  std::vector<double> values = {0.0,
                                0.25,
                                0.5,
                                1.5,
                                2.5,
                                0.49999999999999994,
                                1.0000000000000002,
                                3.4999999999999996,
                                7.5,
                                1e6 + 0.5,
                                0x1p50 + 0.5,
                                0x1p51 - 0.5};
  for (int k = -64; k <= 64; ++k) {
    values.push_back(k / 8.0);
    values.push_back(std::nextafter(k + 0.5, 1e300));
    values.push_back(std::nextafter(k + 0.5, -1e300));
  }
  for (const double v : values)
    for (const double s : {v, -v}) {
      EXPECT_EQ(nearest_integer_by_shift(s), std::nearbyint(s)) << s;
      EXPECT_EQ(std::fabs(nearest_integer_by_shift(s)), std::fabs(std::nearbyint(s))) << s;
      EXPECT_EQ(nearest_integer(s), std::nearbyint(s)) << s;
      EXPECT_EQ(std::fabs(nearest_integer(s)), std::fabs(std::nearbyint(s))) << s;
    }
  EXPECT_TRUE(std::isnan(nearest_integer_by_shift(std::nan(""))));
  EXPECT_EQ(nearest_integer_by_shift(INFINITY), INFINITY);
  EXPECT_EQ(nearest_integer_by_shift(-INFINITY), -INFINITY);
  EXPECT_TRUE(std::isnan(nearest_integer(std::nan(""))));
}

}  // namespace
}  // namespace shearcell
