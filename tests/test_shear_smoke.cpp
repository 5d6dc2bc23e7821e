// Steady shear smoke test (H = 10 d, I = 0.1, frictional, 20 strains: a second or two; over fewer
// strains the block error of sigma_yy in a 100-grain cell exceeds 3 %): the servo holds the
// mean sigma_yy within 3 % of P and the mean velocity profile is linear with slope gamma_dot.
#include <gtest/gtest.h>

#include <cmath>

#include "cli_helpers.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

TEST(ShearSmoke, PressureHeldAndLinearVelocityProfile) {
  const auto dir = testing::fresh_directory("smoke");
  const testing::RemoveOnExit cleanup(dir);
  testing::write_text(dir / "scene.toml", R"(
[cell]
height = 10.0
[flow]
inertial_number = 0.1
[run]
steady_strain = 2.0
measure_strain = 20.0
[output]
frame_interval = 0.1
[analysis]
msd = false
vortices = false
)");
  const auto r = testing::shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                                        (dir / "out").string() + "' --quiet --threads 1",
                                    dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto s = io::SummaryJson::read_numbers(dir / "out" / "summary.json");
  EXPECT_NEAR(s.at("pressure_ratio"), 1.0, 0.03);
  EXPECT_GT(s.at("effective_friction"), 0.2);
  EXPECT_LT(s.at("effective_friction"), 0.6);
  EXPECT_GT(s.at("packing_fraction"), 0.7);
  EXPECT_LT(s.at("packing_fraction"), 0.85);

  // Mean v_x in ten slabs across the cell, over every saved frame of the measured window.
  const io::H5mdReader reader(dir / "out" / "run.h5");
  ASSERT_GE(reader.frame_count(), 30);
  const int slabs = 10;
  std::vector<double> sum(slabs, 0.0), count(slabs, 0.0);
  double height = 0;
  for (std::int64_t k = 0; k < reader.frame_count(); ++k) {
    const auto f = reader.read_frame(k);
    const double h = f.edges[1][1];
    height += h;
    for (std::size_t g = 0; g < f.y.size(); ++g) {
      const int b = std::min(slabs - 1, static_cast<int>(f.y[g] / h * slabs));
      sum[b] += f.vx[g];
      count[b] += 1;
    }
  }
  height /= static_cast<double>(reader.frame_count());
  // Least-squares line through the slab means.
  double sy = 0, sv = 0, syy = 0, syv = 0;
  for (int b = 0; b < slabs; ++b) {
    const double y = (b + 0.5) / slabs * height, v = sum[b] / count[b];
    sy += y;
    sv += v;
    syy += y * y;
    syv += y * v;
  }
  const double slope = (slabs * syv - sy * sv) / (slabs * syy - sy * sy);
  const double intercept = (sv - slope * sy) / slabs;
  EXPECT_NEAR(slope, 0.1, 0.01) << "the mean flow follows gamma_dot";
  EXPECT_NEAR(intercept, -0.1 * height / 2, 0.1) << "zero velocity at mid-height";
  for (int b = 0; b < slabs; ++b) {
    const double y = (b + 0.5) / slabs * height;
    EXPECT_NEAR(sum[b] / count[b], slope * y + intercept, 0.12) << "slab " << b;
  }
}

}  // namespace
}  // namespace shearcell
