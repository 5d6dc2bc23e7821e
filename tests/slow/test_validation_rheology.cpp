// Physics validation (label `slow`): frictional H = 20 d after steady state, 25 strains, at
// I = 0.1 and I = 0.01, and frictionless at I = 0.01, against da Cruz et al. (2005) for 2D disks:
// mu_eff rises roughly linearly from about 0.25 as I -> 0 and the packing falls roughly linearly
// from about 0.80; frictionless near mu 0.1 and packing 0.84. The figures are printed for the
// issue notes; the bands are wide enough for the reference's "roughly".
#include <gtest/gtest.h>

#include <cstdio>

#include "../cli_helpers.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

std::map<std::string, double> run_case(const std::string& name, const std::string& sets) {
  const auto dir = testing::fresh_directory("validation-" + name);
  const testing::RemoveOnExit cleanup(dir);
  const auto r = testing::shearcell(
      "run '" + std::string(SHEARCELL_SOURCE_DIR) + "/configs/paper_frictional.toml' --out '" +
          (dir / "out").string() + "' --quiet --set output.frame_interval=0 " + sets,
      dir);
  EXPECT_EQ(r.status, 0) << r.err;
  auto s = io::SummaryJson::read_numbers(dir / "out" / "summary.json");
  std::printf(
      "[validation] %s: mu_eff %.4f +/- %.4f, phi %.4f +/- %.4f, sigma_yy/P %.4f +/- %.4f, Z %.3f, "
      "I %.4g, D t_i/d^2 %.4g +/- %.2g, D/(d^2 gd) %.4g, l/d %.3f +/- %.3f, %.3g "
      "particle-steps/s\n",
      name.c_str(), s["effective_friction"], s["effective_friction_err"], s["packing_fraction"],
      s["packing_fraction_err"], s["pressure_ratio"], s["pressure_ratio_err"], s["coordination"],
      s["inertial_number"], s["diffusivity"], s["diffusivity_err"],
      s["diffusivity_over_d2_gammadot"], s["vortex_size"], s["vortex_size_err"],
      s["particle_steps_per_second"]);
  return s;
}

TEST(Validation, FrictionalInertialNumberTenth) {
  const auto s = run_case("frictional-I0.1", "--set flow.inertial_number=0.1");
  EXPECT_NEAR(s.at("pressure_ratio"), 1.0, 0.01);
  EXPECT_GT(s.at("effective_friction"), 0.33);  // above the quasi-static 0.25 by a few tenths of I
  EXPECT_LT(s.at("effective_friction"), 0.50);
  EXPECT_GT(s.at("packing_fraction"), 0.75);
  EXPECT_LT(s.at("packing_fraction"), 0.80);
}

TEST(Validation, FrictionalInertialNumberHundredth) {
  const auto s = run_case("frictional-I0.01", "--set flow.inertial_number=0.01");
  EXPECT_NEAR(s.at("pressure_ratio"), 1.0, 0.01);
  EXPECT_GT(s.at("effective_friction"), 0.22);
  EXPECT_LT(s.at("effective_friction"), 0.33);
  EXPECT_GT(s.at("packing_fraction"), 0.78);
  EXPECT_LT(s.at("packing_fraction"), 0.82);
}

TEST(Validation, FrictionlessInertialNumberHundredth) {
  const auto s =
      run_case("frictionless-I0.01", "--set flow.inertial_number=0.01 --set contact.friction=0");
  EXPECT_NEAR(s.at("pressure_ratio"), 1.0, 0.01);
  EXPECT_GT(s.at("effective_friction"), 0.06);
  EXPECT_LT(s.at("effective_friction"), 0.16);
  EXPECT_GT(s.at("packing_fraction"), 0.82);
  EXPECT_LT(s.at("packing_fraction"), 0.86);
}

}  // namespace
}  // namespace shearcell
