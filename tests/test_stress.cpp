// The stress tensor of a hand-built contact network, and its kinetic part, against the hand
// computation sigma = (1/A) [sum f (x) l + sum m v' (x) v'] (compression positive).
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixtures.h"

namespace shearcell {
namespace {

using testing::GrainSpec;

Sample first_sample(Simulation& sim) {
  Sample got;
  bool seen = false;
  for (int k = 0; k < 3 && !seen; ++k)
    sim.advance([&](const Sample& s) {
      if (!seen) got = s;
      seen = true;
    });
  EXPECT_TRUE(seen);
  return got;
}

TEST(Stress, ContactNetworkEqualsHandComputation) {
  Simulation sim;
  auto p = testing::default_parameters(false);
  p.dt = 1e-12;  // so the kinetic part, v(n) = dt/2 a, vanishes against the contact part
  // Three unit disks at rest: a row along x (overlap 0.05) and one above the middle at an angle,
  // one of them across the Lees-Edwards boundary from the other two.
  const double L = 10, H = 10;
  const double ax = 4.0, ay = 9.6, bx = 4.95, by = 9.6;
  const double cx = 4.5 + 0.3, cy = 9.6 + 0.8 - H;  // above the top, stored through its image
  const double offset = 1.7;
  testing::set_up(
      sim, {GrainSpec{ax, ay, 1.0}, GrainSpec{bx, by, 1.0}, GrainSpec{cx - offset + L, cy, 1.2}},
      {L, H, offset, 0.0}, p);
  const Sample s = first_sample(sim);
  // Hand computation, with each pair's branch vector from its geometry.
  double sxx = 0, sxy = 0, syx = 0, syy = 0;
  int contacts = 0;
  auto add = [&](double dx, double dy, double ri, double rj) {
    const double r = std::hypot(dx, dy), overlap = ri + rj - r;
    if (overlap <= 0) return;
    ++contacts;
    const double f = 1000.0 * overlap;
    sxx += f * dx * dx / r;
    sxy += f * dx * dy / r;
    syx += f * dy * dx / r;
    syy += f * dy * dy / r;
  };
  add(bx - ax, by - ay, 0.5, 0.5);
  add(cx - ax, cy + H - ay, 0.5, 0.6);
  add(cx - bx, cy + H - by, 0.5, 0.6);
  ASSERT_GT(sxy * sxy, 0.0);
  ASSERT_EQ(contacts, 2);
  const double area = L * H;
  EXPECT_NEAR(s.stress_xx, sxx / area, 1e-9);
  EXPECT_NEAR(s.stress_xy, sxy / area, 1e-9);
  EXPECT_NEAR(s.stress_yx, syx / area, 1e-9);
  EXPECT_NEAR(s.stress_yy, syy / area, 1e-9);
  EXPECT_NEAR(s.coordination, 2.0 * contacts / 3.0, 1e-12);
}

TEST(Stress, KineticPartUsesTheFluctuatingVelocity) {
  Simulation sim;
  const auto p = testing::default_parameters(false);
  const double L = 10, H = 10, shear = 0.3;
  // No contacts: v(n) = v exactly. The streaming flow gamma_dot (y - H/2) is removed.
  const std::vector<GrainSpec> g{
      {2, 2, 1.0, 0.5, 0.2}, {6, 7, 0.8, -0.1, 0.3}, {8, 4, 1.2, 0.0, -0.4}};
  testing::set_up(sim, g, {L, H, 0.0, shear}, p);
  const Sample s = first_sample(sim);
  double kxx = 0, kxy = 0, kyy = 0;
  for (const auto& q : g) {
    const double m = std::numbers::pi * q.diameter * q.diameter / 4.0;
    const double ux = q.vx - shear * (q.y - H / 2), uy = q.vy;
    kxx += m * ux * ux;
    kxy += m * ux * uy;
    kyy += m * uy * uy;
  }
  EXPECT_NEAR(s.stress_xx, kxx / (L * H), 1e-12);
  EXPECT_NEAR(s.stress_xy, kxy / (L * H), 1e-12);
  EXPECT_NEAR(s.stress_yy, kyy / (L * H), 1e-12);
  EXPECT_EQ(s.coordination, 0.0);
}

}  // namespace
}  // namespace shearcell
