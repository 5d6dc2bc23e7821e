// The automatic end of the transient (src/engine/steady_state.h) on real scenes: the README's quick
// scene is declared steady early; the means measured after the automatic transient agree with
// those after a fixed 20-strain transient (no bias, over several seeds); and the collisional scene,
// whose packing relaxes over some fifteen strains, is not cut short.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cli_helpers.h"
#include "src/core/block_error.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

std::map<std::string, double> run(const std::filesystem::path& dir, const std::string& name,
                                  const std::string& config, const std::string& sets) {
  const auto out = dir / name;
  const auto r =
      testing::shearcell("run '" + std::string(SHEARCELL_SOURCE_DIR) + "/configs/" + config +
                             "' --out '" + out.string() + "' --quiet --threads 1 " + sets,
                         dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return io::SummaryJson::read_numbers(out / "summary.json");
}

const char* kNoAnalyses = " --set analysis.msd=false --set analysis.vortices=false";

TEST(SteadyDetection, QuickSceneIsSteadyByStrainFive) {
  const auto dir = testing::fresh_directory("steady-quick");
  const testing::RemoveOnExit cleanup(dir);
  const auto s =
      run(dir, "quick", "quick.toml", std::string("--set run.measure_strain=1") + kNoAnalyses);
  EXPECT_EQ(s.at("steady_detected"), 1.0);
  EXPECT_LE(s.at("strain_steady"), 5.0);
  EXPECT_GE(s.at("strain_steady"), 2.0);  // the rule decides after 2 strains at the earliest
  EXPECT_LE(s.at("steady_truncation_strain"), s.at("strain_steady") / 2 + 1e-9);
}

struct SeedMean {
  double mean = 0, error = 0;
};
/// Mean over seeds and its standard error from the seed-to-seed scatter.
SeedMean over_seeds(const std::vector<double>& v) {
  const BlockSpread s = block_spread(v);  // the seeds as independent blocks
  return {s.mean, s.standard_error()};
}

TEST(SteadyDetection, AutomaticTransientIsUnbiased) {
  // Six seeds of the quick scene, 10 measured strains after the automatic transient and after a
  // fixed one of 20 strains (the detector's cap). Independent runs: the difference of the two
  // seed means must be within three of its standard errors.
  const auto dir = testing::fresh_directory("steady-bias");
  const testing::RemoveOnExit cleanup(dir);
  std::vector<double> mu_auto, mu_fixed, phi_auto, phi_fixed, strain_auto;
  for (int seed = 1; seed <= 6; ++seed) {
    const std::string common =
        " --set run.measure_strain=10 --set run.seed=" + std::to_string(seed) + kNoAnalyses;
    const auto a = run(dir, "auto" + std::to_string(seed), "quick.toml", common);
    const auto f = run(dir, "fixed" + std::to_string(seed), "quick.toml",
                       "--set run.steady_strain=20" + common);
    mu_auto.push_back(a.at("effective_friction"));
    mu_fixed.push_back(f.at("effective_friction"));
    phi_auto.push_back(a.at("packing_fraction"));
    phi_fixed.push_back(f.at("packing_fraction"));
    strain_auto.push_back(a.at("strain_steady"));
  }
  for (const auto& [name, a, f] :
       {std::tuple{"mu_eff", over_seeds(mu_auto), over_seeds(mu_fixed)},
        std::tuple{"phi", over_seeds(phi_auto), over_seeds(phi_fixed)}}) {
    const double error = std::hypot(a.error, f.error);
    EXPECT_LT(std::fabs(a.mean - f.mean), 3 * error)
        << name << ": auto " << a.mean << " +/- " << a.error << ", fixed " << f.mean << " +/- "
        << f.error;
  }
  // And it saves strain: the automatic transient ends well before the fixed one.
  EXPECT_LT(over_seeds(strain_auto).mean, 8.0);
}

/// Mean of an observable over rows of one phase whose strain lies in [from, to).
double phase_mean(const io::H5mdReader& reader, const std::string& name, int phase, double from,
                  double to) {
  const auto value = reader.read_observable(name).value;
  const auto strain = reader.read_observable("strain").value;
  const auto phases = reader.read_observable("phase").value;
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < value.size(); ++k)
    if (static_cast<int>(phases[k]) == phase && strain[k] >= from && strain[k] < to) {
      sum += value[k];
      ++n;
    }
  return n > 0 ? sum / n : NAN;
}

TEST(SteadyDetection, SlowTransientIsNotCutShort) {
  // configs/collisional.toml (I = 0.5): the packing falls from about 0.75 to 0.66 over some
  // fifteen strains as the cell dilates. The detector must wait for it: the packing it measures
  // agrees with the one after a 60-strain transient, while a measurement started at strain 3
  // would not (which shows the scene is a real test).
  const auto dir = testing::fresh_directory("steady-slow");
  const testing::RemoveOnExit cleanup(dir);
  const std::string common = " --set run.measure_strain=20" + std::string(kNoAnalyses);
  const auto a = run(dir, "auto", "collisional.toml", "--set run.steady_strain_max=100" + common);
  const auto f = run(dir, "fixed", "collisional.toml", "--set run.steady_strain=60" + common);
  EXPECT_EQ(a.at("steady_detected"), 1.0);
  const double error = std::hypot(a.at("packing_fraction_err"), f.at("packing_fraction_err"));
  EXPECT_LT(std::fabs(a.at("packing_fraction") - f.at("packing_fraction")), 3 * error)
      << "auto " << a.at("packing_fraction") << " (steady at strain " << a.at("strain_steady")
      << "), fixed " << f.at("packing_fraction");
  const double mu_error =
      std::hypot(a.at("effective_friction_err"), f.at("effective_friction_err"));
  EXPECT_LT(std::fabs(a.at("effective_friction") - f.at("effective_friction")), 3 * mu_error);
  // The early window: strains 3 to 23 of the shear phase of the same automatic run (the
  // observable strain counts from the start of shear).
  const io::H5mdReader reader(dir / "auto" / "run.h5");
  const double early = phase_mean(reader, "packing_fraction", 1, 3.0, 23.0);
  EXPECT_GT(early - f.at("packing_fraction"), 5 * error) << "early " << early;
  EXPECT_GT(a.at("strain_steady"), 10.0);
}

}  // namespace
}  // namespace shearcell
