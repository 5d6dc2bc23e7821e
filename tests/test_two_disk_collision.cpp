// Two disks, head-on and oblique: the measured restitution, contact duration and conservation laws
// against the analytic clipped spring-dashpot.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "src/engine/contact_model.h"
#include "src/engine/scene_builder.h"
#include "src/engine/simulation.h"

namespace shearcell {
namespace {

struct Collision {
  double restitution;       // -(relative normal velocity after) / (before)
  double overlap_duration;  // time with overlap > 0
  double momentum_error;    // |total momentum after - before| / (m_eff speed)
  double energy_before, energy_after;
  double predicted_duration;
};

double effective_mass(double d1, double d2) {
  const double m1 = std::numbers::pi * d1 * d1 / 4, m2 = std::numbers::pi * d2 * d2 / 4;
  return m1 * m2 / (m1 + m2);
}

/// Shoots disk 1 at disk 0 with relative speed `speed` along a direction making `angle` with the
/// line of centres (impact parameter b = (R0 + R1) sin(angle)), friction `mu`.
Collision collide(double d0, double d1, double speed, double angle, double mu, double restitution,
                  double timestep_fraction = 0.02) {
  Simulation sim;
  const std::vector<double> diameters{d0, d1};
  make_grains(sim.grains, diameters, mu > 0);
  SimulationParameters p;
  p.law = make_contact_parameters(1000.0, restitution, mu, 0.5);
  p.friction = mu > 0;
  const double tc_min =
      contact_durations(effective_mass(0.8, 0.8), 1000.0, p.law.damping_ratio).half_period;
  p.dt = timestep_fraction * tc_min;
  p.sample_interval = 1000000;
  sim.box = {12.0, 12.0, 0.0, 0.0};
  const double reach = 0.5 * (d0 + d1);
  const double b = reach * std::sin(angle);
  sim.grains.x[0] = 6.0;
  sim.grains.y[0] = 6.0;
  sim.grains.x[1] = 6.0 - reach * std::cos(angle) - 0.01;  // a small gap before contact
  sim.grains.y[1] = 6.0 + b;
  // Centre-of-mass frame: velocities opposite, weighted by the other mass.
  const double m0 = sim.grains.mass[0], m1 = sim.grains.mass[1];
  sim.grains.vx[0] = -speed * m1 / (m0 + m1);
  sim.grains.vx[1] = speed * m0 / (m0 + m1);
  sim.set_parameters(p);
  sim.prime();
  auto state = [&](double& px, double& py, double& energy, double& vn) {
    AlignedVector<double> vx, vy, w;
    sim.full_step_velocities(vx, vy, w);
    // Slots may be permuted by the list's spatial sort: sum over slots, masses by slot.
    const auto& m = sim.grains.mass;
    px = m[0] * vx[0] + m[1] * vx[1];
    py = m[0] * vy[0] + m[1] * vy[1];
    energy =
        0.5 * (m[0] * (vx[0] * vx[0] + vy[0] * vy[0]) + m[1] * (vx[1] * vx[1] + vy[1] * vy[1]));
    if (mu > 0)
      energy +=
          0.5 * (w[0] * w[0] / sim.grains.inv_inertia[0] + w[1] * w[1] / sim.grains.inv_inertia[1]);
    const PairSeparation s =
        separation(sim.box, sim.grains.x[0], sim.grains.y[0], sim.grains.x[1], sim.grains.y[1]);
    const double r = std::hypot(s.dx, s.dy);
    vn = ((vx[1] - vx[0]) * s.dx + (vy[1] - vy[0]) * s.dy) / r;
  };
  Collision c{};
  double px0, py0, vn0;
  state(px0, py0, c.energy_before, vn0);
  bool touched = false;
  double energy_max = c.energy_before;
  for (int k = 0; k < 200000; ++k) {
    sim.advance();
    const PairSeparation s =
        separation(sim.box, sim.grains.x[0], sim.grains.y[0], sim.grains.x[1], sim.grains.y[1]);
    const bool overlapping = std::hypot(s.dx, s.dy) < reach;
    if (overlapping) {
      touched = true;
      c.overlap_duration += p.dt;
    }
    double px, py, e, vn;
    state(px, py, e, vn);
    energy_max = std::max(energy_max, e);
    if (touched && !overlapping) {
      c.restitution = -vn / vn0;
      c.momentum_error = std::hypot(px - px0, py - py0) / (speed * m0 * m1 / (m0 + m1));
      c.energy_after = energy_max;
      break;
    }
  }
  c.predicted_duration =
      contact_durations(effective_mass(d0, d1), 1000.0, p.law.damping_ratio).overlap;
  return c;
}

class TwoDiskCollision : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(TwoDiskCollision, HeadOnRestitutionDurationAndMomentum) {
  const auto [d0, d1] = GetParam();
  const Collision c = collide(d0, d1, 1.0, 0.0, 0.5, 0.5);
  // The leapfrog's half-step velocity in the dashpot costs a fraction of a percent here.
  EXPECT_NEAR(c.restitution, 0.5, 0.005) << d0 << "/" << d1;
  EXPECT_NEAR(c.overlap_duration / c.predicted_duration, 1.0, 0.02);
  EXPECT_LT(c.momentum_error, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(SizePairs, TwoDiskCollision,
                         ::testing::Values(std::pair{0.8, 0.8}, std::pair{0.8, 1.2},
                                           std::pair{1.2, 1.2}));

TEST(TwoDiskCollision, HeadOnRestitutionHonouredAcrossTheRange) {
  for (double e : {0.05, 0.1, 0.3, 0.5, 0.9, 1.0}) {
    const Collision c = collide(1.0, 1.0, 1.0, 0.0, 0.0, e);
    EXPECT_NEAR(c.restitution, e, 0.01) << "e = " << e;
  }
}

TEST(TwoDiskCollision, HeadOnRestitutionIndependentOfSpeed) {
  // A linear law's restitution does not depend on the impact speed; what differs between speeds
  // is only where the contact starts within a step, an O(dt) effect that a finer step removes.
  for (double fraction : {0.02, 0.005}) {
    const double slow = collide(0.8, 1.2, 0.05, 0.0, 0.5, 0.5, fraction).restitution;
    const double fast = collide(0.8, 1.2, 2.0, 0.0, 0.5, 0.5, fraction).restitution;
    EXPECT_NEAR(slow, 0.5, fraction) << "dt = " << fraction << " t_c";
    EXPECT_NEAR(fast, 0.5, fraction) << "dt = " << fraction << " t_c";
  }
}

TEST(TwoDiskCollision, ObliqueFrictionalImpactNeverGainsEnergy) {
  for (double angle_deg = 0; angle_deg < 90; angle_deg += 7.5) {
    for (double mu : {0.1, 0.5, 1.0}) {
      const Collision c = collide(0.9, 1.1, 1.0, angle_deg * std::numbers::pi / 180, mu, 0.5);
      EXPECT_LE(c.energy_after, c.energy_before * (1 + 1e-9)) << angle_deg << " deg, mu " << mu;
      EXPECT_LT(c.momentum_error, 1e-12);
    }
  }
}

TEST(TwoDiskCollision, ContactModelClippedRestitutionMatchesNotes) {
  // docs/physics.md, "Contact law": with clipping, the unclipped zeta of e = 0.5, 0.1, 0.9
  // restitutes 0.55, 0.25, 0.902.
  auto unclipped_zeta = [](double e) {
    const double l = std::log(e);
    return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
  };
  EXPECT_NEAR(clipped_restitution(unclipped_zeta(0.5)), 0.55, 0.005);
  EXPECT_NEAR(clipped_restitution(unclipped_zeta(0.1)), 0.25, 0.005);
  EXPECT_NEAR(clipped_restitution(unclipped_zeta(0.9)), 0.902, 0.001);
  // Continuous through critical damping.
  EXPECT_NEAR(clipped_restitution(1.0 - 1e-7), clipped_restitution(1.0 + 1e-7), 1e-4);
  // The shortest duration (docs/physics.md): 0.0510 t_i for a 0.8/0.8 pair at k_n = 1000 (unclipped
  // zeta).
  EXPECT_NEAR(contact_durations(effective_mass(0.8, 0.8), 1000, unclipped_zeta(0.5)).half_period,
              0.0510, 0.0005);
}

}  // namespace
}  // namespace shearcell
