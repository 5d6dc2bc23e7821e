// Energy conservation of the integrator. With restitution 1 the dashpot vanishes (zeta = 0) and
// with friction 0 there is no tangential spring, so in a fixed cell without shear the total
// energy, kinetic plus the elastic k_n delta^2 / 2 of every contact, is conserved by the dynamics;
// the scheme (velocity Verlet in leapfrog form, ARCHITECTURE.md) keeps its error bounded and of
// order dt^2. Here: a dense random packing with random velocities, 1e5 steps without drift, and
// the convergence order of the energy error over time-step fractions 0.04 .. 0.005 (printed). The
// 1e6-step version is in tests/slow/test_hard_cases_slow.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "hard_cases.h"

namespace shearcell {
namespace {

using testing::ElasticGas;
using testing::EnergyTrace;

TEST(Energy, ElasticGasStateIsWhatTheTestNeeds) {
  ElasticGas gas(120, 0.82, 0.02, 5);
  EXPECT_EQ(gas.sim.parameters().law.damping_ratio, 0.0) << "e = 1 must give no dashpot";
  EXPECT_FALSE(gas.sim.parameters().friction);
  EXPECT_EQ(gas.sim.box.shear_rate, 0.0);
  EXPECT_EQ(gas.sim.control, CellControl::Fixed);
  // A dense-ish packing: many contacts at any time, a sizeable elastic share of the energy.
  const testing::EnergyParts e = gas.energy();
  EXPECT_GT(e.contacts, 20);
  EXPECT_GT(e.elastic, 0.01 * e.kinetic);
  // No net momentum (the cell would otherwise drift: harmless, but not the test).
  double px = 0, py = 0;
  for (std::size_t k = 0; k < gas.sim.grains.size(); ++k) {
    px += gas.sim.grains.mass[k] * gas.sim.grains.vx[k];
    py += gas.sim.grains.mass[k] * gas.sim.grains.vy[k];
  }
  EXPECT_NEAR(px, 0.0, 1e-9);
  EXPECT_NEAR(py, 0.0, 1e-9);
}

TEST(Energy, BoundedOverAHundredThousandSteps) {
  ElasticGas gas(120, 0.82, 0.02, 5);
  const EnergyTrace trace = gas.run(100000, 10);
  std::printf(
      "[energy] 1e5 steps at dt = 0.02 t_c: max |E - E0| / E0 = %.3g, drift (last - first tenth) "
      "%.3g, %lld list builds\n",
      trace.max_relative_error, trace.relative_drift, static_cast<long long>(gas.sim.list.builds));
  // The error is a random walk of per-collision errors: ~1e-3 after 1e5 steps (measured 1.2e-3 to
  // 1.4e-3 as the summation order changes), ~5e-3 after 1e6 (slow suite). A systematic drift
  // (a missed contact, a lagging force) would show as a steady climb far above this.
  EXPECT_LT(trace.max_relative_error, 3e-3);
  EXPECT_LT(std::fabs(trace.relative_drift), 3e-3);
  EXPECT_GT(gas.sim.list.builds, 50) << "the grains should move: the test needs list rebuilds";
}

TEST(Energy, ErrorFallsAsTheSquareOfTheStep) {
  const std::vector<double> fractions = {0.04, 0.02, 0.01, 0.005};
  const double duration = 2.0;  // t_i: hundreds of collisions among 120 grains
  std::vector<double> log_dt, log_err;
  for (const double f : fractions) {
    double error = 0;
    // The same physical state at t = 0 for every step, averaged over three packings.
    for (const std::uint64_t seed : {5u, 6u, 7u}) {
      ElasticGas gas(120, 0.82, f, seed);
      const auto steps =
          static_cast<std::int64_t>(std::llround(duration / gas.sim.parameters().dt));
      error += gas.run(steps, 1).mean_relative_error / 3.0;
    }
    std::printf("[energy] dt = %.3f t_c: mean |E - E0| / E0 over %.0f t_i = %.4g\n", f, duration,
                error);
    log_dt.push_back(std::log(f));
    log_err.push_back(std::log(error));
  }
  // Least-squares slope of log error against log dt.
  const double n = static_cast<double>(fractions.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < fractions.size(); ++k) {
    sx += log_dt[k];
    sy += log_err[k];
    sxx += log_dt[k] * log_dt[k];
    sxy += log_dt[k] * log_err[k];
  }
  const double order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  std::printf("[energy] measured convergence order of the energy error: %.3f\n", order);
  EXPECT_GT(order, 1.6);
  EXPECT_LT(order, 2.4);
  // Each halving of the step helps (no plateau from round-off or from a missed contact).
  for (std::size_t k = 1; k < fractions.size(); ++k) EXPECT_LT(log_err[k], log_err[k - 1]);
}

}  // namespace
}  // namespace shearcell
