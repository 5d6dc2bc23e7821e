// `shearcell analyze DIR` on saved frames gives the online path's values: the vortex statistics
// exactly (same snapshots, same code), the diffusivity within its error (frames sample the MSD more
// coarsely than the run does).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "cli_helpers.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

TEST(Analyze, FramesReproduceTheOnlineAnalysis) {
  const auto dir = testing::fresh_directory("analyze");
  const testing::RemoveOnExit cleanup(dir);
  testing::write_text(dir / "scene.toml", R"(
[cell]
height = 10.0
[flow]
inertial_number = 0.3
[run]
steady_strain = 1.0
measure_strain = 12.0
[output]
frame_interval = 0.05
[analysis]
snapshots = 30
fit_from = 1.0
)");
  const auto out = dir / "out";
  auto r = testing::shearcell(
      "run '" + (dir / "scene.toml").string() + "' --out '" + out.string() + "' --quiet", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto online = io::SummaryJson::read_numbers(out / "summary.json");
  const std::string summary_text = testing::read_text(out / "summary.json");
  r = testing::shearcell("analyze '" + out.string() + "' --quiet", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto offline = io::SummaryJson::read_numbers(out / "analysis.json");
  for (const char* key : {"vortex_size", "vortex_size_err", "vortex_count",
                          "vortex_fraction_of_grains", "vortex_snapshots"}) {
    ASSERT_TRUE(std::isfinite(online.at(key))) << key;
    EXPECT_EQ(online.at(key), offline.at(key)) << key;
  }
  const double d_on = online.at("diffusivity"), d_off = offline.at("diffusivity");
  const double err = std::hypot(online.at("diffusivity_err"), offline.at("diffusivity_err"));
  ASSERT_TRUE(std::isfinite(d_on));
  ASSERT_TRUE(std::isfinite(d_off));
  EXPECT_LT(std::fabs(d_on - d_off), 3 * err) << d_on << " vs " << d_off;
  EXPECT_LT(std::fabs(d_on - d_off), 0.2 * d_on);
  // The offline arrays beside the run's own in run.h5, whose summary is untouched.
  const io::H5mdReader reader(out / "run.h5");
  EXPECT_TRUE(reader.has_analysis_array("offline/pair_correlation/g"));
  EXPECT_TRUE(reader.has_analysis_array("offline/msd/value"));
  EXPECT_TRUE(reader.has_analysis_array("msd/value"));
  EXPECT_EQ(testing::read_text(out / "summary.json"), summary_text);
}

TEST(Analyze, RefusesADirectoryWithoutFrames) {
  const auto dir = testing::fresh_directory("analyze-empty");
  const testing::RemoveOnExit cleanup(dir);
  const auto r = testing::shearcell("analyze '" + dir.string() + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("run directory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace shearcell
