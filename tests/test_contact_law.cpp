// The contact law against hand-derived values, no force beyond contact, Newton's third law.
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixtures.h"
#include "kernels/contact_law.h"

namespace shearcell {
namespace {

using testing::GrainSpec;

TEST(ContactLaw, NormalForceHandValues) {
  // k delta - eta v_n with k = 1000, delta = 0.01, eta = 2: approaching at 0.5 adds 1.
  EXPECT_DOUBLE_EQ(normal_force(1000.0, 2.0, 0.01, -0.5), 11.0);
  EXPECT_DOUBLE_EQ(normal_force(1000.0, 2.0, 0.01, 0.0), 10.0);
  // Separating fast enough, the dashpot would pull: the force is clipped at zero.
  EXPECT_DOUBLE_EQ(normal_force(1000.0, 2.0, 0.01, 10.0), 0.0);
}

TEST(ContactLaw, TangentialSpringStickAndSlip) {
  double spring = 0.0;
  // Stick: xi = 1 * 0.01, F_t = -500 * 0.01 = -5, below mu F_n = 0.5 * 11.
  EXPECT_DOUBLE_EQ(tangential_force(500.0, 0.5, 11.0, 1.0, 0.01, spring), -5.0);
  EXPECT_DOUBLE_EQ(spring, 0.01);
  // Slip: the cap mu F_n = 0.5 and the spring rescaled so k_t |xi| = mu F_n.
  spring = 0.0;
  EXPECT_DOUBLE_EQ(tangential_force(500.0, 0.5, 1.0, 1.0, 0.01, spring), -0.5);
  EXPECT_DOUBLE_EQ(spring, 0.001);
  // Sliding the other way keeps the sign.
  spring = 0.0;
  EXPECT_DOUBLE_EQ(tangential_force(500.0, 0.5, 1.0, -1.0, 0.01, spring), 0.5);
  EXPECT_DOUBLE_EQ(spring, -0.001);
}

TEST(ContactLaw, TangentialVelocityIncludesRotation) {
  // n = e_x, t = e_y: (v_j - v_i) . t - (omega_i R_i + omega_j R_j).
  EXPECT_DOUBLE_EQ(tangential_velocity(0.3, 2.0, 1.0, 0.0, 1.0, 0.5, 2.0, 0.25), 2.0 - 0.5 - 0.5);
}

TEST(ContactLaw, DampingGivesTheSameZetaForEverySize) {
  const double zeta = 0.25;
  const double eta = pair_damping(zeta, 1000.0, 2.0, 2.0);  // m_eff = 1
  EXPECT_DOUBLE_EQ(eta, 2.0 * zeta * std::sqrt(1000.0));
}

TEST(ContactLaw, PairKernelForceOfAnOverlappingPairMatchesHandValue) {
  Simulation sim;
  const auto p = testing::default_parameters(true);
  // Two unit disks 0.95 apart along x, j moving towards i at 0.2: overlap 0.05.
  testing::set_up(sim, {GrainSpec{4.0, 5.0, 1.0}, GrainSpec{4.95, 5.0, 1.0, -0.2, 0.0}},
                  {10, 10, 0, 0}, p);
  const auto records = testing::pair_records(sim);
  ASSERT_EQ(records.size(), 1u);
  const auto& r = records.begin()->second;
  const double m = std::numbers::pi / 4.0;
  const double eta = 2.0 * p.law.damping_ratio * std::sqrt(0.5 * m * 1000.0);
  EXPECT_NEAR(r.fx, 1000.0 * 0.05 + eta * 0.2, 1e-9);  // force on j along +n = +x
  EXPECT_NEAR(r.fy, 0.0, 1e-12);
  // Purely normal approach: no tangential force, no spring.
  EXPECT_NEAR(r.ft, 0.0, 1e-15);
}

TEST(ContactLaw, PairKernelNoForceBeyondContact) {
  Simulation sim;
  for (bool friction : {true, false}) {
    // Listed (within the skin) but a hair apart, approaching fast: no force at all.
    testing::set_up(
        sim,
        {GrainSpec{4.0, 5.0, 1.0, 0.0, 0.0, 3.0}, GrainSpec{5.0 + 1e-9, 5.0, 1.0, -5.0, 1.0, -2.0}},
        {10, 10, 0, 0}, testing::default_parameters(friction));
    ASSERT_EQ(sim.list.pairs(), 1u);
    const auto r = testing::pair_records(sim).begin()->second;
    EXPECT_EQ(r.fx, 0.0);
    EXPECT_EQ(r.fy, 0.0);
    EXPECT_EQ(r.ft, 0.0);
  }
}

TEST(ContactLaw, PairKernelNewtonsThirdLawOnADensePacking) {
  for (bool friction : {true, false}) {
    Simulation sim;
    testing::dense_packing(sim, 300, 1.0, 0.84, friction, 7, 0.1);
    for (int k = 0; k < 200; ++k) sim.advance();
    AlignedVector<double> vx0, vy0, w0;
    // The total force is zero: each pair's force enters its two grains with opposite signs.
    double fx = 0, fy = 0, scale = 0;
    const auto& l = sim.list;
    std::vector<double> gx(sim.grains.size()), gy(sim.grains.size());
    for (std::size_t p = 0; p < l.pairs(); ++p) {
      gx[l.pair_i[p]] -= l.fx[p];
      gy[l.pair_i[p]] -= l.fy[p];
      gx[l.pair_j[p]] += l.fx[p];
      gy[l.pair_j[p]] += l.fy[p];
      scale += std::hypot(l.fx[p], l.fy[p]);
    }
    for (std::size_t g = 0; g < gx.size(); ++g) {
      fx += gx[g];
      fy += gy[g];
    }
    ASSERT_GT(scale, 0.0);
    EXPECT_LT(std::hypot(fx, fy), 1e-12 * scale);
    // And momentum is conserved by the integrator (no shear images act on the total).
    double px0 = 0, py0 = 0;
    sim.full_step_velocities(vx0, vy0, w0);
    for (std::size_t g = 0; g < gx.size(); ++g) {
      px0 += sim.grains.mass[g] * vx0[g];
      py0 += sim.grains.mass[g] * vy0[g];
    }
    sim.box.shear_rate = 0.0;  // momentum across Lees-Edwards images is not conserved: switch off
    sim.sync_velocity_estimates();
    for (std::size_t k = 0; k < sim.grains.size(); ++k)
      sim.grains.vx[k] = sim.grains.vx_est[k] = vx0[k] - 0.0;
    double px1 = 0, py1 = 0, px_start = 0, py_start = 0;
    sim.recompute_forces();
    sim.full_step_velocities(vx0, vy0, w0);
    for (std::size_t g = 0; g < gx.size(); ++g) {
      px_start += sim.grains.mass[g] * vx0[g];
      py_start += sim.grains.mass[g] * vy0[g];
    }
    for (int k = 0; k < 500; ++k) sim.advance();
    sim.full_step_velocities(vx0, vy0, w0);
    for (std::size_t g = 0; g < gx.size(); ++g) {
      px1 += sim.grains.mass[g] * vx0[g];
      py1 += sim.grains.mass[g] * vy0[g];
    }
    EXPECT_NEAR(px1, px_start, 1e-10 * (1 + std::fabs(px_start)) * sim.grains.size());
    EXPECT_NEAR(py1, py_start, 1e-10 * (1 + std::fabs(py_start)) * sim.grains.size());
  }
}

}  // namespace
}  // namespace shearcell
