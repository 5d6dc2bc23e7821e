// Hard cases stay numerically stable (docs/limits.md): extreme contact laws, inertial numbers and
// size distributions run end to end without NaN, with bounded overlaps, every grain once inside
// the cell and mean sigma_yy servoed to P; grains exactly on the cell's edges, an offset that has
// accumulated a million strains and the smallest accepted cells behave; every limit the engine
// refuses is refused with exit 2 and a message naming the key. The long versions are in
// tests/slow/test_hard_cases_slow.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "cli_helpers.h"
#include "engine_fixtures.h"
#include "hard_cases.h"
#include "kernels/cell_grid.h"
#include "kernels/lees_edwards.h"
#include "src/config/config_schema.h"

namespace shearcell {
namespace {

using testing::GrainSpec;
using testing::HardCaseResult;
using testing::run_hard_case;

// ---- Extreme scenes, end to end -----------------------------------------------------------------
// The base scene is testing::kHardCaseScene (about 80 grains, I = 0.1, k_n = 1000 P, e = 0.5,
// mu = 0.5, p = 0.2, 2 strains to steady state, 20 measured). Each case changes one thing. The
// overlap bounds are about three times the largest overlap measured (docs/limits.md): a static
// contact carries up to ~10 P d, so delta / d ~ 10 P / k_n, plus the collisional v sqrt(m / k_n).

struct ExtremeCase {
  const char* name;
  const char* sets;
  double measure_strain;
  double max_overlap;  ///< bound on max overlap / d
  double max_error;    ///< the pressure_ratio_err the window must reach; 0: sigma_yy is checked
                       ///< in the slow suite only (the window here is too short)
};

class HardCases : public ::testing::TestWithParam<ExtremeCase> {};

TEST_P(HardCases, ExtremeStableBoundedAndServoedToP) {
  const ExtremeCase& c = GetParam();
  const std::string measure = " --set run.measure_strain=" + std::to_string(c.measure_strain);
  const HardCaseResult r = run_hard_case(c.name, std::string(c.sets) + measure);
  ASSERT_TRUE(r.ran);
  EXPECT_LT(r.max_overlap, c.max_overlap) << c.name;
  EXPECT_GT(r.max_overlap, 0.0) << c.name << ": a sheared packing has contacts";
  if (c.max_error > 0) testing::expect_pressure_servoed(r, c.measure_strain, c.max_error, c.name);
  // The servo holds H within a few per cent once steady (the target is 8 d).
  EXPECT_GT(r.min_height_measured, 0.8 * 8.0) << c.name;
  EXPECT_LT(r.max_height_measured, 1.25 * 8.0) << c.name;
}

INSTANTIATE_TEST_SUITE_P(
    OneAtATime, HardCases,
    ::testing::Values(
        ExtremeCase{"soft_k100", "--set contact.stiffness=100", 20, 0.25, 0.06},
        // Ten times the steps per strain of the others, and a sigma_yy so intermittent (bursts of
        // 5 P between near-zero stretches) that 5 strains give an error near 1: stability here,
        // sigma_yy over a long window in the slow suite.
        ExtremeCase{"stiff_k1e5", "--set contact.stiffness=1e5 --set run.steady_strain=1", 5, 0.003,
                    0},
        ExtremeCase{"restitution_0.05", "--set contact.restitution=0.05", 20, 0.05, 0.08},
        ExtremeCase{"restitution_1", "--set contact.restitution=1.0", 20, 0.05, 0.08},
        ExtremeCase{"frictionless", "--set contact.friction=0", 20, 0.05, 0.08},
        ExtremeCase{"friction_1", "--set contact.friction=1", 20, 0.05, 0.08},
        ExtremeCase{"monodisperse", "--set grains.polydispersity=0", 20, 0.05, 0.08},
        ExtremeCase{"polydispersity_0.5", "--set grains.polydispersity=0.5", 20, 0.05, 0.08}),
    [](const auto& info) {
      std::string n = info.param.name;
      for (char& ch : n)
        if (ch == '.') ch = '_';
      return n;
    });

// I = 1: collisional, coordination below 1, most contacts gone at any instant. The servo's rate
// is capped at 1 % of H per t_i and a strain takes 1 t_i here, so the cell must neither run away
// (H growing for ever while sigma_yy > P, or shrinking while the gas carries no stress) nor
// collapse: it dilates from packing 0.78 to about 0.55 in the 80 strains before the window (at 40
// it is still dilating, and sigma_yy is 1.12 +/- 0.04 P).
TEST(HardCases, CollisionalInertialNumberOneKeepsTheCellBounded) {
  const double measure = 40;
  const HardCaseResult r = run_hard_case(
      "collisional_I1",
      "--set flow.inertial_number=1 --set run.steady_strain=80 --set run.measure_strain=40 "
      "--set output.frame_interval=1");
  ASSERT_TRUE(r.ran);
  // Collisional: delta / d ~ v_n t_c / (pi d) with impact speeds of a few gamma_dot d (measured
  // 0.057).
  EXPECT_LT(r.max_overlap, 0.15);
  EXPECT_LT(r.summary.at("coordination"), 1.0) << "the case should be near dilute";
  EXPECT_LT(r.summary.at("packing_fraction"), 0.65);
  // Bounded: the cell dilates (phi 0.78 -> ~0.55, H 8 -> ~11 d) and then stays put.
  EXPECT_LT(r.max_height, 2.0 * 8.0);
  EXPECT_GT(r.min_height, 0.8 * 8.0);
  EXPECT_LT(r.max_height_measured / r.min_height_measured, 1.15)
      << "H still drifting in the window";
  testing::expect_pressure_servoed(r, measure, 0.08, "collisional_I1");
}

// ---- The servo's rate cap biases sigma_yy
// ------------------------------------------------------------ dH/dt / H = k_p (sigma_yy - P) / P
// is clamped to +/- 0.01 / t_i (simulation.cpp), which with k_p t_i = 0.01 (k_n = 1000 P) clips
// every filtered sigma_yy above 2 P. sigma_yy >= 0 is bounded below but jammed bursts reach 30 P,
// so the clamp discards part of every excess and none of the deficits, and the mean sigma_yy
// settles above P: in the smallest cells, pooled over three seeds, 1.19 +/- 0.04 P (p = 0.2)
// and 1.62 +/- 0.16 P (monodisperse, which jams in bursts); with the cap at 0.1 / t_i, 1.00
// and 1.00. (Fixed: shear now has its own cap, normal_stress_rate_cap = 0.1 / t_i.) The pooled
// tolerance is the t quantile of 3 x 19 degrees of freedom.
TEST(HardCases, ServoMeanStressIsPInTheSmallestCells) {
  for (const auto& [name, sets] :
       {std::pair<std::string, std::string>{"smallest", "--set cell.height=5.34"},
        {"smallest_monodisperse", "--set cell.height=4.63 --set grains.polydispersity=0"}}) {
    double sum = 0, variance = 0;
    const int seeds = 3;
    for (int seed = 1; seed <= seeds; ++seed) {
      const HardCaseResult r =
          run_hard_case(name + "_seed" + std::to_string(seed),
                        sets +
                            " --set run.steady_strain=10 --set run.measure_strain=20 "
                            "--set output.frame_interval=2 --set run.seed=" +
                            std::to_string(seed));
      ASSERT_TRUE(r.ran);
      sum += r.summary.at("pressure_ratio");
      variance += std::pow(r.summary.at("pressure_ratio_err"), 2);
    }
    const double mean = sum / seeds, err = std::sqrt(variance) / seeds;
    std::printf("[servo] %s: pooled sigma_yy / P = %.3f +/- %.3f\n", name.c_str(), mean, err);
    EXPECT_LE(std::fabs(mean - 1.0), 3.3 * err) << name << ": " << mean << " +/- " << err;
  }
}

// ---- The smallest cells
// ---------------------------------------------------------------------------- The neighbour
// stencil needs 4 x 3 cells of one list radius (largest diameter + skin = 1.5 d at p = 0.2) with a
// margin of 10 % for the servo (more for soft contacts): at aspect 1.25 the smallest accepted cell
// is 4 x 1.5 / 0.9 / 1.25 = 5.333 d high, 36 grains, under 3 grains across per neighbour cell.

testing::CommandResult run_briefly(const std::string& name, const std::string& sets) {
  const auto dir = testing::fresh_directory("brief-" + name);
  const testing::RemoveOnExit cleanup(dir);
  testing::write_text(dir / "scene.toml", testing::kHardCaseScene);
  return testing::shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                                (dir / "out").string() +
                                "' --quiet --threads 1 --stop-after-steps 1 " + sets,
                            dir);
}

void expect_refused(const testing::CommandResult& r, const std::string& key) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message: " << r.err;
}

TEST(HardCases, SmallestCellJustBelowIsRefusedNamingCellHeight) {
  expect_refused(run_briefly("below", "--set cell.height=5.33"), "cell.height");
  // Soft contacts compress the packing further under P: their smallest cell is larger.
  expect_refused(run_briefly("soft-below", "--set cell.height=5.72 --set contact.stiffness=10"),
                 "cell.height");
  // A grain count sets the cell's size itself: too few grains name grains.count.
  expect_refused(run_briefly("count-below", "--set grains.count=35"), "grains.count");
  expect_refused(run_briefly("count-two", "--set grains.count=2"), "grains.count");
  // And a cell.height too small for the stencil does not matter when the count makes it large.
  const auto many = run_briefly("count-large", "--set grains.count=3000 --set cell.height=3");
  EXPECT_EQ(many.status, 0) << many.err;
}

TEST(HardCases, SmallestCellJustAboveRunsCorrectly) {
  for (const auto& [name, sets, overlap] :
       {std::tuple<std::string, std::string, double>{"smallest_H5.34", "--set cell.height=5.34",
                                                     0.05},
        {"smallest_N36", "--set grains.count=36", 0.05},
        // k_n = 10 P (the softest allowed) packs to ~0.97: before the stiffness-dependent margin
        // this cell passed the check and the run then died in the neighbour list.
        {"smallest_soft_k10", "--set cell.height=5.74 --set contact.stiffness=10", 0.4}}) {
    const HardCaseResult r = run_hard_case(name, sets + " --set run.measure_strain=10");
    ASSERT_TRUE(r.ran) << name;
    EXPECT_LE(r.grains, 42) << name;
    EXPECT_LT(r.max_overlap, overlap) << name;
    testing::expect_pressure_servoed(r, 10, 0.25, name);
  }
}

/// Dense random packing of n frictional grains with polydispersity p, in a cell of aspect
/// `aspect`, compressed to `packing`, then sheared at `shear_rate`.
void sheared_packing(Simulation& sim, std::int64_t n, double p, double aspect, double packing,
                     double shear_rate, std::uint64_t seed) {
  testing::dense_packing(sim, n, aspect, packing, true, seed, shear_rate, p);
}

/// Every pair that touches (brute force over all pairs, minimum image) is in the list exactly once
/// and carries a force; no pair that does not touch carries one. Returns the touching pairs.
int expect_list_complete(const Simulation& sim, const std::string& where) {
  const Grains& g = sim.grains;
  const std::size_t n = g.size();
  std::map<std::pair<std::int64_t, std::int64_t>, int> listed;
  std::map<std::pair<std::int64_t, std::int64_t>, double> force;
  for (std::size_t p = 0; p < sim.list.pairs(); ++p) {
    const std::int64_t a = g.id[sim.list.pair_i[p]], b = g.id[sim.list.pair_j[p]];
    const auto key = std::make_pair(std::min(a, b), std::max(a, b));
    ++listed[key];
    force[key] = std::hypot(sim.list.fx[p], sim.list.fy[p]);
  }
  for (const auto& [key, count] : listed) EXPECT_EQ(count, 1) << where << ": pair listed twice";
  int touching = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const PairSeparation s = separation(sim.box, g.x[i], g.y[i], g.x[j], g.y[j]);
      const double overlap = g.radius[i] + g.radius[j] - std::hypot(s.dx, s.dy);
      const auto key = std::make_pair(std::min(g.id[i], g.id[j]), std::max(g.id[i], g.id[j]));
      if (overlap > 1e-12) {
        ++touching;
        EXPECT_EQ(listed.count(key), 1u)
            << where << ": touching pair " << key.first << "-" << key.second << " (overlap "
            << overlap << ") missing from the list";
      } else if (overlap < -1e-12 && listed.count(key)) {
        EXPECT_EQ(force[key], 0.0) << where << ": force on a pair that does not touch";
      }
    }
  }
  return touching;
}

TEST(HardCases, SmallestCellNeighbourListOnAFourByThreeGridMissesNoContact) {
  for (const double p : {0.2, 0.5}) {
    Simulation sim;
    // About 4 x 3 list radii: 30 grains at p = 0.2, 40 at p = 0.5.
    const std::int64_t n = p < 0.3 ? 30 : 40;
    sheared_packing(sim, n, p, 1.33, 0.8, 1.0, 7);
    // Agitated, so that grains cross the edges often.
    std::mt19937_64 rng(11);
    std::normal_distribution<double> kick(0.0, 0.7);
    sim.sync_velocity_estimates();
    for (std::size_t k = 0; k < sim.grains.size(); ++k) {
      sim.grains.vx[k] = sim.grains.vx_est[k] = sim.grains.vx[k] + kick(rng);
      sim.grains.vy[k] = sim.grains.vy_est[k] = kick(rng);
    }
    sim.recompute_forces();
    const CellGrid grid = CellGrid::over(sim.box, sim.list.list_radius());
    ASSERT_EQ(grid.nx, 4) << "p = " << p << ", L = " << sim.box.length;
    ASSERT_EQ(grid.ny, 3) << "p = " << p << ", H = " << sim.box.height;
    const std::int64_t crossings = sim.crossings;
    int touching = 0;
    for (int step = 0; step < 4000; ++step) {
      sim.advance();
      if (step % 10 == 0)
        touching += expect_list_complete(
            sim, "p = " + std::to_string(p) + ", step " + std::to_string(step));
      if (::testing::Test::HasFailure()) return;
    }
    EXPECT_GT(touching, 100);
    EXPECT_GT(sim.crossings - crossings, 5) << "the test needs boundary crossings";
    std::vector<std::int64_t> ids(sim.grains.id.begin(), sim.grains.id.end());
    std::sort(ids.begin(), ids.end());
    for (std::size_t k = 0; k < ids.size(); ++k) ASSERT_EQ(ids[k], static_cast<std::int64_t>(k));
  }
}

// ---- Grains exactly on the cell's edges
// -------------------------------------------------------------

constexpr double kL = 10.0, kH = 8.0, kOffset = 3.3, kShear = 0.5;  // image velocity 4

struct Wrapped {
  double x, y, vx;
  int crossed;
};
Wrapped wrapped(const LeesEdwardsBox& box, double x, double y, double vx) {
  Wrapped w{x, y, vx, 0};
  w.crossed = wrap_into_cell(box, w.x, w.y, w.vx);
  return w;
}

TEST(HardCases, BoundaryWrapIntoCellOnTheEdges) {
  const LeesEdwardsBox box{kL, kH, kOffset, kShear};
  const double below_l = std::nextafter(kL, 0.0), below_h = std::nextafter(kH, 0.0);
  // Inside, on the lower edges and just below the upper ones: untouched.
  for (const auto& [x, y] :
       {std::pair{0.0, 0.0}, {below_l, 4.0}, {5.0, below_h}, {below_l, below_h}, {0.0, below_h}}) {
    const Wrapped w = wrapped(box, x, y, 1.0);
    EXPECT_EQ(w.x, x);
    EXPECT_EQ(w.y, y);
    EXPECT_EQ(w.vx, 1.0);
    EXPECT_EQ(w.crossed, 0);
  }
  // x exactly L, or a hair below 0 (x + L rounds to L): x = 0.
  for (const double x : {kL, -1e-300, -0.25 * (kL - below_l)}) {
    const Wrapped w = wrapped(box, x, 4.0, 1.0);
    EXPECT_EQ(w.x, 0.0) << x;
    EXPECT_EQ(w.crossed, 0);
  }
  // -0.0 is inside: it compares equal to 0.
  EXPECT_EQ(wrapped(box, -0.0, 4.0, 1.0).x, 0.0);
  EXPECT_EQ(wrapped(box, 5.0, -0.0, 1.0).crossed, 0);
  // y exactly H crosses the top: y = 0, shifted by -offset in x and by -gamma_dot H in v_x.
  Wrapped w = wrapped(box, 5.0, kH, 1.0);
  EXPECT_EQ(w.crossed, 1);
  EXPECT_EQ(w.y, 0.0);
  EXPECT_DOUBLE_EQ(w.x, 5.0 - kOffset);
  EXPECT_DOUBLE_EQ(w.vx, 1.0 - kShear * kH);
  // ...and wraps x when the shift takes it below 0.
  w = wrapped(box, 1.0, kH, 1.0);
  EXPECT_NEAR(w.x, 1.0 - kOffset + kL, 1e-14);
  EXPECT_GE(w.x, 0.0);
  EXPECT_LT(w.x, kL);
  // An offset of exactly L is an offset of 0 for positions (the velocity still shifts).
  const LeesEdwardsBox full{kL, kH, kL, kShear};
  w = wrapped(full, 5.0, kH, 1.0);
  EXPECT_EQ(w.x, 5.0);
  EXPECT_EQ(w.y, 0.0);
  w = wrapped(full, 5.0, -0.5, 1.0);
  EXPECT_EQ(w.x, 5.0);
  EXPECT_EQ(w.y, kH - 0.5);
  w = wrapped(full, 0.0, kH, 1.0);
  EXPECT_EQ(w.x, 0.0);
}

// A grain that drifts below y = 0 by less than half an ulp of H (|y| < 4.4e-16 at H = 8) comes back
// at y = -|y| + H, which rounds to exactly H: wrap_into_cell then resets y to 0 but keeps the shift
// of the bottom crossing (x + offset, v_x + gamma_dot H), so the grain jumps by the offset along x
// into whatever sits there. The right result is the point it is at: (x, 0) with its own v_x.
// (Fixed in kernels/lees_edwards.h.)
TEST(HardCases, BoundaryGrainDriftingBelowZeroByLessThanAnUlpStaysPut) {
  const LeesEdwardsBox box{kL, kH, kOffset, kShear};
  for (const double y : {-1e-300, -1e-17, -0.25 * (kH - std::nextafter(kH, 0.0))}) {
    const Wrapped w = wrapped(box, 5.0, y, 1.0);
    EXPECT_EQ(w.y, 0.0) << y;
    EXPECT_EQ(w.x, 5.0) << y << ": the grain jumped along x";
    EXPECT_EQ(w.vx, 1.0) << y;
  }
  // The same through a step of the engine: a free grain at y = ulp(dt) below dt moving down at 1.
  Simulation sim;
  const auto p = testing::default_parameters(true);
  const double y0 = std::nextafter(p.dt, 0.0);  // y0 - dt = -ulp: lands at -2e-19
  testing::set_up(sim, {GrainSpec{5.0, y0, 1.0, 0.0, -1.0}, GrainSpec{1.0, 4.0, 1.0}}, box, p);
  sim.advance();
  const std::size_t k = testing::slot_of(sim, 0);
  EXPECT_EQ(sim.grains.y[k], 0.0);
  EXPECT_NEAR(sim.grains.x[k], 5.0, 1e-12) << "the grain jumped along x by the offset";
  EXPECT_NEAR(sim.grains.vx[k], 0.0, 1e-12);
}

TEST(HardCases, BoundarySeparationOnTheEdges) {
  for (const double offset : {0.0, kOffset, std::nextafter(kL, 0.0), kL}) {
    const LeesEdwardsBox box{kL, kH, offset, kShear};
    // Across x = 0 / x = L: the nearest copy is a hair away.
    PairSeparation s = separation(box, 0.0, 4.0, std::nextafter(kL, 0.0), 4.0);
    EXPECT_EQ(s.image, 0);
    EXPECT_LE(std::fabs(s.dx), 2e-15) << offset;
    EXPECT_EQ(s.dy, 0.0);
    // Across y = 0 / y = H: j at the top is the copy below, shifted by -offset.
    s = separation(box, 2.0, 0.0, 2.0 + offset - (offset >= kL ? kL : 0.0),
                   std::nextafter(kH, 0.0));
    EXPECT_EQ(s.image, 1);
    EXPECT_LE(std::fabs(s.dy), 2e-15) << offset;
    EXPECT_LE(std::fabs(s.dx), 4e-15) << offset;
    // The corner: (0, 0) and (L - tiny, H - tiny) with offset exactly 0 or L touch; with another
    // offset the copy below is offset away.
    s = separation(box, 0.0, 0.0, std::nextafter(kL, 0.0), std::nextafter(kH, 0.0));
    double expected_dx = -offset;
    expected_dx -= kL * std::nearbyint(expected_dx / kL);
    EXPECT_NEAR(s.dx, expected_dx, 4e-15) << offset;
    // Offset L and offset 0 are the same cell.
    const PairSeparation a = separation(box, 7.0, 7.6, 1.0, 0.3);
    const PairSeparation b =
        separation({kL, kH, offset >= kL ? 0.0 : offset, kShear}, 7.0, 7.6, 1.0, 0.3);
    EXPECT_NEAR(a.dx, b.dx, 1e-14);
    EXPECT_EQ(a.dy, b.dy);
  }
}

/// The lab-frame picture of a few grains mapped into the cell (an independent writing of the
/// Lees–Edwards convention): a grain below y = 0 is stored through the image below, at
/// (x + offset, y + H) moving gamma_dot H faster; above H through the image above.
std::vector<GrainSpec> into_cell(std::vector<GrainSpec> grains, const LeesEdwardsBox& box) {
  for (GrainSpec& g : grains) {
    if (g.y < 0) {
      g.y += box.height;
      g.x += box.offset;
      g.vx += box.shear_rate * box.height;
    } else if (g.y >= box.height) {
      g.y -= box.height;
      g.x -= box.offset;
      g.vx -= box.shear_rate * box.height;
    }
    g.x -= box.length * std::floor(g.x / box.length);
  }
  return grains;
}

// Four touching grains around the corner (0, 0) of the cell, one exactly at (0, 0), the others
// stored across x = 0, across y = 0 and across both, against the same cluster in the middle of the
// cell: the Lees–Edwards cell is translation invariant, so the pair forces (normal, dashpot and
// friction) agree at every step, while the corner grains cross the edges.
TEST(HardCases, BoundaryCornerClusterEqualsTheSameClusterInsideTheCell) {
  // Overlaps 0.013 (0-1) and 0.025 (1-3) to start with; 0-2 is 1e-4 apart and closing.
  const std::vector<GrainSpec> cluster = {{0.0, 0.0, 1.0, 0.3, -0.4, 0.5},
                                          {-1.03, 0.12, 1.1, 0.6, -0.1, -0.2},
                                          {0.1, -0.97, 0.95, -0.2, 0.5, 0.1},
                                          {-0.93, -0.9, 1.0, 0.4, 0.3, 0.3}};
  for (const double offset : {kOffset, kL, std::nextafter(kL, 0.0), 0.0}) {
    const LeesEdwardsBox box{kL, kH, offset, kShear};
    std::vector<GrainSpec> middle = cluster;
    for (GrainSpec& g : middle) {
      g.x += 0.5 * kL;
      g.y += 0.5 * kH;
    }
    std::vector<GrainSpec> corner = into_cell(cluster, box);
    ASSERT_EQ(corner[0].x, 0.0);
    ASSERT_EQ(corner[0].y, 0.0);
    Simulation a, b;
    const auto p = testing::default_parameters(true);
    testing::set_up(a, middle, box, p);
    testing::set_up(b, corner, box, p);
    double largest_ft = 0;
    for (int step = 0; step < 300; ++step) {
      const auto fa = testing::pair_records(a), fb = testing::pair_records(b);
      for (const auto& [ids, f] : fa) {
        const bool touching = f.fx != 0.0 || f.fy != 0.0;
        if (!fb.count(ids)) {
          ASSERT_FALSE(touching) << "offset " << offset << ", step " << step
                                 << ": pair missing in the corner";
          continue;
        }
        const auto& g = fb.at(ids);
        ASSERT_NEAR(f.fx, g.fx, 1e-8) << "offset " << offset << ", step " << step;
        ASSERT_NEAR(f.fy, g.fy, 1e-8) << "offset " << offset << ", step " << step;
        ASSERT_NEAR(f.ft, g.ft, 1e-8) << "offset " << offset << ", step " << step;
        largest_ft = std::max(largest_ft, std::fabs(f.ft));
      }
      for (const auto& [ids, g] : fb) {
        if (!fa.count(ids)) {
          ASSERT_TRUE(g.fx == 0.0 && g.fy == 0.0) << "offset " << offset << ": extra force";
        }
      }
      a.advance();
      b.advance();
    }
    EXPECT_GT(largest_ft, 1e-3) << "the test needs sliding contacts";
    EXPECT_GT(b.crossings, 0) << "offset " << offset;
  }
}

/// A free grain moved by exactly one step of the engine (no contact: a = 0, so v(n + 1/2) = v and
/// the position advances by exactly dt v).
TEST(HardCases, BoundaryGrainsDriftingExactlyOntoTheEdges) {
  const auto p = testing::default_parameters(true);
  const double dt = p.dt;
  for (const double offset : {kOffset, kL}) {
    const LeesEdwardsBox box{kL, kH, offset, kShear};
    // y0 such that y0 + dt * 1 is exactly H; x0 such that x0 + dt * 1 is exactly L.
    double y0 = kH - dt, x0 = kL - dt;
    while (y0 + dt < kH) y0 = std::nextafter(y0, kH);
    while (y0 + dt > kH) y0 = std::nextafter(y0, 0.0);
    while (x0 + dt < kL) x0 = std::nextafter(x0, kL);
    while (x0 + dt > kL) x0 = std::nextafter(x0, 0.0);
    ASSERT_EQ(y0 + dt, kH);
    ASSERT_EQ(x0 + dt, kL);
    Simulation sim;
    testing::set_up(sim,
                    {GrainSpec{5.0, y0, 1.0, 0.0, 1.0},     // onto y = H
                     GrainSpec{x0, 2.0, 1.0, 1.0, 0.0},     // onto x = L
                     GrainSpec{7.5, 0.0, 1.0, 0.0, -1.0},   // from y = 0 downwards
                     GrainSpec{0.0, 5.5, 1.0, -1.0, 0.0}},  // from x = 0 leftwards
                    box, p);
    sim.advance();
    // Grains that cross come back through the image of the cell at the end of the step.
    const double offset_after = sim.box.offset;
    const auto& g = sim.grains;
    std::size_t k = testing::slot_of(sim, 0);
    EXPECT_EQ(g.y[k], 0.0) << offset;
    double expected_x = 5.0 - offset_after;
    expected_x -= kL * std::floor(expected_x / kL);
    EXPECT_NEAR(g.x[k], expected_x, 1e-14) << offset;
    EXPECT_NEAR(g.vx[k], -kShear * kH, 1e-14);
    k = testing::slot_of(sim, 1);
    EXPECT_EQ(g.x[k], 0.0) << offset;
    EXPECT_EQ(g.y[k], 2.0);
    k = testing::slot_of(sim, 2);
    EXPECT_EQ(g.y[k], kH - dt);
    expected_x = 7.5 + offset_after;
    expected_x -= kL * std::floor(expected_x / kL);
    EXPECT_NEAR(g.x[k], expected_x, 1e-14) << offset;
    EXPECT_NEAR(g.vx[k], kShear * kH, 1e-14);
    k = testing::slot_of(sim, 3);
    EXPECT_EQ(g.x[k], kL - dt);
    EXPECT_EQ(sim.crossings, 2);
    EXPECT_GE(sim.box.offset, 0.0);
    EXPECT_LT(sim.box.offset, kL);
    for (std::size_t m = 0; m < g.size(); ++m) {
      EXPECT_TRUE(g.x[m] >= 0.0 && g.x[m] < kL && g.y[m] >= 0.0 && g.y[m] < kH) << m;
    }
  }
}

// ---- An offset that has accumulated a million strains
// --------------------------------------------- The offset is kept reduced into [0, L) at every
// step and the accumulated strain never enters the dynamics, so a cell that has been sheared 1e6
// strains must behave like a fresh one: what a million strains stresses is the reduction itself
// (here with steps that advance the offset by many L at once) and the precision of x - k offset (a
// reduced offset keeps it at ulp(L)).

/// Two far-apart grains in a cell sheared so fast that 1e6 strains take 81,000 steps (each step
/// advances the offset by 9.876 L). Returns the simulation at strain 1e6.
Simulation million_strain_cell() {
  Simulation sim;
  auto p = testing::default_parameters(true);
  testing::set_up(sim, {GrainSpec{2.0, 2.0, 1.0}, GrainSpec{7.0, 5.5, 1.0}}, {kL, kH, 0.0, 0.0}, p);
  sim.box.shear_rate = 12.345 / p.dt;  // strain 12.345 per step
  // Both grains move with the streaming flow, so they stay apart.
  for (std::size_t k = 0; k < 2; ++k)
    sim.grains.vx[k] = sim.grains.vx_est[k] = streaming_velocity(sim.box, sim.grains.y[k]);
  // The offset accumulated (from the engine's own increment) and reduced in extended precision.
  long double expected = 0;
  const double advance = sim.box.shear_rate * sim.box.height * p.dt;
  while (sim.strain < 1e6) {
    sim.advance();
    expected += advance;
    expected -= kL * std::floor(expected / kL);
    if (!(sim.box.offset >= 0.0 && sim.box.offset < kL)) {
      ADD_FAILURE() << "offset " << sim.box.offset << " outside [0, L) at step " << sim.step;
      break;
    }
    // Each step rounds the sum offset + 98.76 once: at most ulp(100) / 2 = 7e-15, so after 8e4
    // steps 6e-10 at worst.
    long double error = std::fabs(static_cast<long double>(sim.box.offset) - expected);
    error = std::min(error, kL - error);
    if (error > 1e-9L) {
      ADD_FAILURE() << "offset drifted by " << static_cast<double>(error) << " at step "
                    << sim.step;
      break;
    }
  }
  return sim;
}

TEST(HardCases, MillionStrainsOffsetStaysReducedAndExact) {
  const Simulation sim = million_strain_cell();
  EXPECT_NEAR(sim.strain, 1e6, 20.0);
  EXPECT_EQ(sim.crossings, 0);
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_TRUE(std::isfinite(sim.grains.x[k]) && sim.grains.x[k] < kL);
}

// The sliding, rotating frictional pair of test_lees_edwards.cpp, straddling the top edge of a
// cell whose offset is the one 1e6 strains left (and whose strain and time are 1e6 and 2e6 t_i),
// against the same pair in the middle of the cell: the forces agree at every step of the contact.
TEST(HardCases, MillionStrainsContactAcrossTheBoundaryEqualsTheInBoxMirror) {
  const Simulation old = million_strain_cell();
  const double offset = old.box.offset;
  // And an offset reduced from 1e6 L-equivalents added in double: it lands within ulp(1e7).
  double raw = kOffset + 1e6 * kL;
  raw -= kL * std::floor(raw / kL);
  EXPECT_NEAR(raw, kOffset, 2e-9);
  for (const double o : {offset, raw}) {
    const auto p = testing::default_parameters(true);
    const GrainSpec i_in{4.0, 5.0, 1.0, 0.1, 1.2, 0.7};
    const GrainSpec j_in{4.6, 5.75, 1.0, -0.3, 0.9, -0.2};
    const LeesEdwardsBox box{kL, kH, o, kShear};
    Simulation inside, across;
    testing::set_up(inside, {i_in, j_in}, box, p);
    const double shift = 7.985 - i_in.y;  // i just below the top, j above it (stored below)
    std::vector<GrainSpec> straddling = {i_in, j_in};
    for (GrainSpec& g : straddling) g.y += shift;
    testing::set_up(across, into_cell(straddling, box), box, p);
    across.strain = old.strain;
    across.time = old.time;
    across.step = old.step;
    ASSERT_GT(across.grains.y[testing::slot_of(across, 0)], 7.9);
    ASSERT_LT(across.grains.y[testing::slot_of(across, 1)], 1.0);
    double largest_ft = 0;
    for (int step = 0; step < 400; ++step) {
      const auto a = testing::pair_records(inside), b = testing::pair_records(across);
      // The lists are rebuilt at different steps: a pair one of them dropped must be apart.
      if (a.empty() || b.empty()) {
        for (const auto* r : {&a, &b}) {
          for (const auto& [ids, f] : *r) {
            ASSERT_TRUE(f.fx == 0.0 && f.fy == 0.0) << "step " << step;
          }
        }
      }
      if (!a.empty() && !b.empty()) {
        const auto& fa = a.begin()->second;
        const auto& fb = b.begin()->second;
        ASSERT_NEAR(fa.fx, fb.fx, 1e-7) << "offset " << o << ", step " << step;
        ASSERT_NEAR(fa.fy, fb.fy, 1e-7) << "offset " << o << ", step " << step;
        ASSERT_NEAR(fa.ft, fb.ft, 1e-7) << "offset " << o << ", step " << step;
        ASSERT_NEAR(fa.spring, fb.spring, 1e-9) << "offset " << o << ", step " << step;
        largest_ft = std::max(largest_ft, std::fabs(fa.ft));
      }
      inside.advance();
      across.advance();
    }
    EXPECT_GT(largest_ft, 1e-3);
    EXPECT_GE(across.crossings, 1);
  }
}

// A dense sheared packing continued at strain 1e6 (and time 1e7 t_i) steps exactly as at strain 0:
// nothing in a step reads the accumulated strain or time; and with the offset reduced from 1e6
// L-equivalents (within 1e-9 of the original) it keeps running without NaN or runaway overlaps.
TEST(HardCases, MillionStrainsDenseShearKeepsWorkingAtAMillionStrains) {
  Simulation fresh;
  testing::dense_packing(fresh, 120, 1.0, 0.8, true, 3, 0.3);
  Simulation aged = fresh;
  aged.strain = 1e6;
  aged.time = 1e7;
  Simulation reduced = aged;
  double raw = fresh.box.offset + 1e6 * fresh.box.length;
  raw -= fresh.box.length * std::floor(raw / fresh.box.length);
  reduced.box.offset = raw;
  for (int step = 0; step < 3000; ++step) {
    fresh.advance();
    aged.advance();
    reduced.advance();
  }
  EXPECT_TRUE(fresh.grains.x == aged.grains.x);
  EXPECT_TRUE(fresh.grains.y == aged.grains.y);
  EXPECT_TRUE(fresh.grains.vx == aged.grains.vx);
  EXPECT_EQ(fresh.box.offset, aged.box.offset);
  EXPECT_NEAR(aged.strain - 1e6, fresh.strain, 1e-6);
  double worst = 0;
  const Grains& g = reduced.grains;
  for (std::size_t i = 0; i < g.size(); ++i) {
    ASSERT_TRUE(std::isfinite(g.x[i]) && std::isfinite(g.vx[i]) && std::isfinite(g.vy[i]));
    ASSERT_TRUE(g.x[i] >= 0 && g.x[i] < reduced.box.length && g.y[i] >= 0 &&
                g.y[i] < reduced.box.height);
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      const PairSeparation s = separation(reduced.box, g.x[i], g.y[i], g.x[j], g.y[j]);
      worst = std::max(worst, g.radius[i] + g.radius[j] - std::hypot(s.dx, s.dy));
    }
  }
  EXPECT_LT(worst, 0.05);
  expect_list_complete(reduced, "reduced offset");
}

// ---- Every limit the engine refuses
// --------------------------------------------------------------- Each config key's allowed range
// (config_schema.cpp, the comments of DIR/config.toml) is refused just outside both ends, at the
// command line, with exit 2 and one message naming the key; every real key refuses nan and inf.
// docs/limits.md lists them all (checked below).

std::string value_text(const config_schema::KeySpec& spec, double v) {
  const bool integer =
      std::holds_alternative<std::int64_t& (*)(SceneConfig&)>(spec.field) ||
      std::holds_alternative<std::optional<std::int64_t>& (*)(SceneConfig&)>(spec.field);
  return integer ? std::to_string(static_cast<long long>(v)) : config_schema::format_real(v, true);
}

bool is_integer(const config_schema::KeySpec& spec) {
  return std::holds_alternative<std::int64_t& (*)(SceneConfig&)>(spec.field) ||
         std::holds_alternative<std::optional<std::int64_t>& (*)(SceneConfig&)>(spec.field);
}

bool is_number(const config_schema::KeySpec& spec) {
  return !std::holds_alternative<bool& (*)(SceneConfig&)>(spec.field) &&
         !std::holds_alternative<std::string& (*)(SceneConfig&)>(spec.field);
}

TEST(HardCases, LimitsEveryConfigRangeIsRefusedAtBothEnds) {
  const auto dir = testing::fresh_directory("limits");
  const testing::RemoveOnExit cleanup(dir);
  testing::write_text(dir / "scene.toml", testing::kHardCaseScene);
  int refusals = 0;
  auto refuse = [&](const config_schema::KeySpec& spec, const std::string& value) {
    std::string context;
    // The constant-volume keys are only allowed with flow.pressure_control = false.
    if (spec.name == "flow.packing_fraction")
      context = "--set flow.pressure_control=false --set flow.shear_rate=1 ";
    if (spec.name == "flow.shear_rate")
      context = "--set flow.pressure_control=false --set flow.packing_fraction=0.8 ";
    const auto r = testing::shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                                          (dir / "out").string() + "' --quiet " + context +
                                          "--set " + std::string(spec.name) + "=" + value,
                                      dir);
    SCOPED_TRACE(std::string(spec.name) + " = " + value);
    expect_refused(r, std::string(spec.name));
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "run.h5"));
    ++refusals;
  };
  for (const auto& spec : config_schema::keys()) {
    if (!is_number(spec)) continue;
    const config_schema::Range& range = spec.range;
    const bool integer = is_integer(spec);
    if (std::isfinite(range.min)) {
      const double below = range.min_exclusive ? range.min
                           : integer           ? range.min - 1
                                               : std::nextafter(range.min, -INFINITY);
      refuse(spec, value_text(spec, below));
    }
    if (std::isfinite(range.max)) {
      const double above = range.max_exclusive ? range.max
                           : integer           ? range.max + 1
                                               : std::nextafter(range.max, INFINITY);
      refuse(spec, value_text(spec, above));
    }
    if (!integer) {
      refuse(spec, "nan");
      refuse(spec, "inf");
    }
  }
  // The choice and the boolean keys refuse anything else.
  refuse(config_schema::keys()[0], "\"big\"");
  for (const auto& spec : config_schema::keys()) {
    if (spec.name == "run.precision") refuse(spec, "\"single\"");
    if (spec.name == "flow.pressure_control") refuse(spec, "1");
    if (spec.name == "run.steady_strain") refuse(spec, "\"soon\"");
  }
  EXPECT_GT(refusals, 90);
}

// Refusals that need more than one key, and the scene-level ones of src/engine/scene.cpp.
TEST(HardCases, LimitsSceneLevelRefusals) {
  struct Refusal {
    const char* sets;
    const char* names;
  };
  for (const Refusal& r : {
           Refusal{"--set cell.height=3", "cell.height"},
           Refusal{"--set cell.height=6 --set cell.aspect=0.2", "cell.height"},
           Refusal{"--set cell.height=5.7 --set contact.stiffness=10", "cell.height"},
           Refusal{"--set grains.count=20", "grains.count"},
           Refusal{"--set grains.count=20 --set flow.pressure_control=false --set "
                   "flow.packing_fraction=0.8 "
                   "--set flow.shear_rate=0.1",
                   "grains.count"},
           Refusal{"--set flow.pressure_control=false --set flow.packing_fraction=0.8 --set "
                   "flow.shear_rate=0",
                   "flow.shear_rate"},
           Refusal{"--set contact.restitution=1 --set contact.friction=0", "contact.restitution"},
           Refusal{"--set contact.restitution=1 --set contact.friction=0 --set "
                   "flow.pressure_control=false "
                   "--set flow.packing_fraction=0.8 --set flow.shear_rate=0.1",
                   "contact.friction"},
           Refusal{"--set flow.pressure_control=false", "flow.packing_fraction"},
           Refusal{"--set flow.pressure_control=false --set flow.packing_fraction=0.8",
                   "flow.shear_rate"},
           Refusal{"--set flow.packing_fraction=0.8", "flow.pressure_control"},
           Refusal{"--set flow.shear_rate=0.1", "flow.pressure_control"},
           Refusal{"--threads 2000", "threads"},
           Refusal{"--set cell.heigth=8", "cell.height"},
       }) {
    SCOPED_TRACE(r.sets);
    expect_refused(run_briefly("scene", r.sets), r.names);
  }
  // Just inside each scene-level limit runs (64 steps).
  for (const char* sets :
       {"--set cell.height=5.34", "--set cell.height=5.74 --set contact.stiffness=10",
        "--set grains.count=36", "--set contact.restitution=1",
        "--set contact.friction=0 --set contact.restitution=0.999"}) {
    const auto r = run_briefly("inside", sets);
    EXPECT_EQ(r.status, 0) << sets << ": " << r.err;
  }
}

TEST(HardCases, LimitsDocumentedInLimitsMd) {
  const std::string doc =
      testing::read_text(std::filesystem::path(SHEARCELL_SOURCE_DIR) / "docs" / "limits.md");
  ASSERT_FALSE(doc.empty());
  for (const auto& spec : config_schema::keys()) {
    if (!is_number(spec) && spec.choices.empty()) continue;
    std::string quoted(1, '`');
    quoted.append(spec.name).push_back('`');
    EXPECT_NE(doc.find(quoted), std::string::npos) << spec.name << " is not in docs/limits.md";
  }
  for (const char* test :
       {"HardCases.LimitsEveryConfigRangeIsRefusedAtBothEnds", "HardCases.LimitsSceneLevelRefusals",
        "HardCases.SmallestCellJustBelowIsRefusedNamingCellHeight"})
    EXPECT_NE(doc.find(test), std::string::npos) << test;
}

}  // namespace
}  // namespace shearcell
