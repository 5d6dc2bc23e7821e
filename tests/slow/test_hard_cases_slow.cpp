// Long hard cases (label `slow`, docs/limits.md): the quasi-static end I = 1e-4, stiff contacts
// over a long window, the smallest accepted cells over several seeds, the servo beyond the
// inertial number where a steady state exists, and the energy of an elastic frictionless gas over
// 1e6 steps. The short versions are in tests/test_hard_cases.cpp and tests/test_energy.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "../hard_cases.h"

namespace shearcell {
namespace {

using testing::HardCaseResult;
using testing::run_hard_case;

// I = 1e-4: 1e7 steps per strain, so a short window (0.1 strain to settle from the prepared
// packing, 0.2 measured, 5 blocks). Quasi-static: the servo is fast against the flow, and sigma_yy
// stays within a few tenths of a per cent of P.
TEST(HardCasesSlow, QuasiStaticInertialNumber) {
  const HardCaseResult r =
      run_hard_case("quasi_static_I1e-4",
                    "--set flow.inertial_number=1e-4 --set run.steady_strain=0.1 "
                    "--set run.measure_strain=0.2 --set output.frame_interval=0.02");
  ASSERT_TRUE(r.ran);
  EXPECT_LT(r.max_overlap, 0.05);
  EXPECT_GT(r.summary.at("coordination"), 2.5) << "a quasi-static packing is well connected";
  testing::expect_pressure_servoed(r, 0.2, 0.02, "quasi_static_I1e-4");
  // The shear dilates the prepared packing by about 2 % over the first tenths of a strain.
  EXPECT_LT(r.max_height_measured / r.min_height_measured, 1.05);
}

// k_n = 1e5 P: sigma_yy comes in bursts (force chains jam the cell, then break; in the 80-grain
// cell 25 strains still leave an error of 0.28), so a cell twice as high (320 grains) and 20
// strains.
TEST(HardCasesSlow, StiffContactsLongWindow) {
  const HardCaseResult r =
      run_hard_case("stiff_k1e5_H16",
                    "--set contact.stiffness=1e5 --set cell.height=16 --set run.steady_strain=1 "
                    "--set run.measure_strain=20 --set output.frame_interval=2");
  ASSERT_TRUE(r.ran);
  EXPECT_LT(r.max_overlap, 0.003);
  testing::expect_pressure_servoed(r, 20, 0.12, "stiff_k1e5_H16");
  EXPECT_GT(r.min_height_measured, 0.9 * 16);
  EXPECT_LT(r.max_height_measured, 1.1 * 16);
}

// The smallest accepted cells (docs/limits.md) over six seeds each: every run ends, stays sound and
// servoes sigma_yy to P.
TEST(HardCasesSlow, SmallestCellsOverSeeds) {
  for (const auto& [name, sets, overlap] :
       {std::tuple<std::string, std::string, double>{"smallest", "--set cell.height=5.34", 0.05},
        {"smallest_soft_k10", "--set cell.height=5.74 --set contact.stiffness=10", 0.4},
        {"smallest_monodisperse", "--set cell.height=4.63 --set grains.polydispersity=0", 0.05},
        {"smallest_p0.5", "--set cell.height=6.41 --set grains.polydispersity=0.5", 0.05}}) {
    for (int seed = 1; seed <= 6; ++seed) {
      const std::string case_name = name + "_seed" + std::to_string(seed);
      const HardCaseResult r = run_hard_case(
          case_name, sets + " --set run.measure_strain=10 --set run.seed=" + std::to_string(seed));
      ASSERT_TRUE(r.ran) << case_name;
      EXPECT_LT(r.max_overlap, overlap) << case_name;
      // 27 monodisperse grains jam in bursts: errors up to 0.6.
      testing::expect_pressure_servoed(r, 10, 0.8, case_name);
    }
  }
}

// I = 4 has no steady state under an imposed P (docs/limits.md): the gas only dilutes, sigma_yy
// stays above P and the cell grows. The engine must stay sound while it does: the servo's rate
// cap (SimulationParameters::normal_stress_rate_cap, per t_i) bounds the growth, and nothing turns
// non-finite.
TEST(HardCasesSlow, BeyondTheSteadyRangeTheCellGrowsAtTheCapOnly) {
  const double strain = 400, inertial = 4;
  const double cap = SimulationParameters{}.normal_stress_rate_cap;
  const HardCaseResult r = run_hard_case(
      "runaway_I4",
      "--set flow.inertial_number=4 --set run.steady_strain=400 --set run.measure_strain=400 "
      "--set output.frame_interval=10");
  ASSERT_TRUE(r.ran);
  EXPECT_GT(r.summary.at("pressure_ratio"), 1.5) << "no steady state was expected at I = 4";
  // The preparation starts at 11.1 d (packing 0.4) and ends near 8 d; then 800 strains = 200 t_i
  // at a growth rate of at most the cap.
  const double shear_time = 2 * strain / inertial;
  EXPECT_LT(r.max_height, std::max(11.1, 8.2 * std::exp(cap * shear_time)) * 1.01);
  EXPECT_GT(r.max_height, 2 * 8.0) << "the cell should have grown";
}

// I = 1 with the default servo and the automatic steady-state detection: the cell dilates from
// packing 0.78 to 0.56 (H 8 -> 11 d) before the detection may accept it. (At the former gain
// k_p t_i = 0.002 this took ~100 strains, the detection accepted too early and the window measured
// 1.37 +/- 0.04 P.)
TEST(HardCasesSlow, CollisionalDefaultServoAutoSteadyReachesP) {
  const HardCaseResult r =
      run_hard_case("collisional_I1_default_servo",
                    "--set flow.inertial_number=1 --set run.steady_strain=auto "
                    "--set run.steady_strain_max=200 --set run.measure_strain=20 "
                    "--set output.frame_interval=1");
  ASSERT_TRUE(r.ran);
  testing::expect_pressure_servoed(r, 20, 0.08, "collisional_I1_default_servo");
}

// The elastic frictionless gas of tests/test_energy.cpp over 1e6 steps at dt = t_c / 50: the
// energy error is a random walk of the per-collision errors (no systematic drift: its sign changes
// with the seed and the skin), reaching a few 1e-3 of E.
TEST(HardCasesSlow, EnergyBoundedOverAMillionSteps) {
  testing::ElasticGas gas(120, 0.82, 0.02, 5);
  const testing::EnergyTrace trace = gas.run(1000000, 100);
  const std::size_t m = trace.energy.size();
  for (int k = 1; k <= 10; ++k) {
    const std::size_t i = std::min(m - 1, m * k / 10);
    std::printf("[energy] step %7zu: (E - E0) / E0 = %+.3e\n", i * 100,
                (trace.energy[i] - trace.initial) / trace.initial);
  }
  std::printf("[energy] 1e6 steps: max |E - E0| / E0 = %.3g, drift %.3g\n",
              trace.max_relative_error, trace.relative_drift);
  EXPECT_LT(trace.max_relative_error, 1e-2);
  EXPECT_LT(std::fabs(trace.relative_drift), 1e-2);
}

}  // namespace
}  // namespace shearcell
