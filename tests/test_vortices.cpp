// VortexDetector and UnionFind: clustering of hand-built triangle sets with known answers (labels
// by size, ties by grain list), Lees–Edwards corrected edge velocities, and a rigid rotating patch
// found as one vortex, inside the cell and straddling the sheared boundary, on a hand-built
// lattice triangulation and (when available) on PeriodicDelaunay of a disordered packing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "src/analysis/vortices.h"
#include "src/engine/state_archive.h"

#if __has_include("src/analysis/delaunay.h")
#include "src/analysis/delaunay.h"
#define SHEARCELL_TEST_HAS_DELAUNAY 1
#endif

namespace shearcell {
namespace {

// neighbors[t][k] from shared vertex pairs: the triangle across the edge opposite vertex k, or -1
// on an open boundary.
void fill_neighbors(PeriodicTriangulation& triangulation) {
  std::map<std::pair<std::int32_t, std::int32_t>, std::vector<std::pair<std::int32_t, int>>> slots;
  for (std::size_t t = 0; t < triangulation.triangles.size(); ++t) {
    const auto& v = triangulation.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = v[(k + 1) % 3], b = v[(k + 2) % 3];
      slots[{std::min(a, b), std::max(a, b)}].push_back({static_cast<std::int32_t>(t), k});
    }
  }
  triangulation.neighbors.assign(triangulation.triangles.size(), {-1, -1, -1});
  for (const auto& [edge, sides] : slots) {
    ASSERT_LE(sides.size(), 2u) << "edge " << edge.first << "-" << edge.second;
    if (sides.size() == 2) {
      triangulation.neighbors[sides[0].first][sides[0].second] = sides[1].first;
      triangulation.neighbors[sides[1].first][sides[1].second] = sides[0].first;
    }
  }
}

std::vector<std::vector<std::int32_t>> vortices_of(const VortexDetector& detector) {
  std::vector<std::vector<std::int32_t>> out;
  for (std::size_t v = 0; v < detector.vortex_count(); ++v) {
    const auto grains = detector.vortex_grains(v);
    out.emplace_back(grains.begin(), grains.end());
  }
  return out;
}

// A triangular lattice of columns x rows grains (rows even), spacing 1, row spacing sqrt(3)/2, in a
// Lees–Edwards cell whose offset is a whole number of spacings so that the lattice continues across
// the sheared boundary; the triangulation is built by hand. Positions are jittered, which keeps the
// triangulation valid (not necessarily Delaunay: the detector does not need it to be).
struct Lattice {
  LeesEdwardsBox box;
  std::vector<double> x, y;
  PeriodicTriangulation triangulation;
};

Lattice make_lattice(int columns, int rows, int offset_columns, double shear_rate, double jitter,
                     std::uint64_t seed) {
  Lattice lattice;
  const double row_height = std::sqrt(3.0) / 2.0;
  lattice.box = {static_cast<double>(columns), rows * row_height,
                 static_cast<double>(offset_columns), shear_rate};
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> shake(-jitter, jitter);
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < columns; ++i) {
      double x = i + 0.5 * (r % 2) + shake(generator);
      x -= columns * std::floor(x / columns);
      lattice.x.push_back(x);
      lattice.y.push_back((r + 0.5) * row_height + shake(generator));
    }
  }
  const auto grain = [&](int r, int i) {
    if (r == rows) {  // the image of row 0 above the cell: grain j appears at column j + offset
      r = 0;
      i -= offset_columns;
    }
    return static_cast<std::int32_t>(r * columns + ((i % columns) + columns) % columns);
  };
  auto& triangles = lattice.triangulation.triangles;
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < columns; ++i) {
      if (r % 2 == 0) {  // row above sits half a spacing left: (r + 1, i) at x = i + 1/2
        triangles.push_back({grain(r, i), grain(r, i + 1), grain(r + 1, i)});
        triangles.push_back({grain(r, i), grain(r + 1, i), grain(r + 1, i - 1)});
      } else {  // row above sits half a spacing right: (r + 1, i + 1) at x = i + 1
        triangles.push_back({grain(r, i), grain(r, i + 1), grain(r + 1, i + 1)});
        triangles.push_back({grain(r, i), grain(r + 1, i + 1), grain(r + 1, i)});
      }
    }
  }
  fill_neighbors(lattice.triangulation);
  return lattice;
}

// Rigid rotation omega about c for the grains within `radius` of c (minimum image), random lab
// velocities (streaming profile + noise) elsewhere. Each patch grain's velocity is set in the frame
// of c: the copy of it next to c (k cells down) must move at u, so the grain moves at u + k gamma
// H.
struct Motion {
  std::vector<double> vx, vy;
  std::vector<std::int32_t> patch;
};

Motion rotating_patch(const LeesEdwardsBox& box, std::span<const double> x,
                      std::span<const double> y, double cx, double cy, double radius, double omega,
                      double noise, std::uint64_t seed) {
  Motion motion;
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> kick(-noise, noise);
  const double centre_vx = streaming_velocity(box, cy);
  for (std::size_t g = 0; g < x.size(); ++g) {
    const PairSeparation s = separation(box, cx, cy, x[g], y[g]);
    const double kx = kick(generator), ky = kick(generator);
    if (s.dx * s.dx + s.dy * s.dy < radius * radius) {
      motion.vx.push_back(centre_vx - omega * s.dy + s.image * box.image_velocity());
      motion.vy.push_back(omega * s.dx);
      motion.patch.push_back(static_cast<std::int32_t>(g));
    } else {
      motion.vx.push_back(streaming_velocity(box, y[g]) + kx);
      motion.vy.push_back(ky);
    }
  }
  return motion;
}

// The patch is one vortex: the only vortex holding two or more patch grains holds all of them, and
// every triangle of patch grains is jammed.
void expect_patch_is_one_vortex(const VortexDetector& detector, const Motion& motion,
                                const PeriodicTriangulation& triangulation) {
  const std::set<std::int32_t> patch(motion.patch.begin(), motion.patch.end());
  ASSERT_GE(patch.size(), 20u);
  int holding_several = 0;
  for (std::size_t v = 0; v < detector.vortex_count(); ++v) {
    const auto grains = detector.vortex_grains(v);
    const auto inside = std::count_if(grains.begin(), grains.end(),
                                      [&](std::int32_t g) { return patch.count(g) > 0; });
    if (inside < 2) continue;
    ++holding_several;
    EXPECT_EQ(static_cast<std::size_t>(inside), patch.size()) << "vortex " << v;
    EXPECT_EQ(v, 0u) << "the patch is the largest vortex";
  }
  EXPECT_EQ(holding_several, 1);
  // Background triangles jammed by chance along the rim may join it, but only a few grains.
  ASSERT_GE(detector.vortex_count(), 1u);
  EXPECT_LE(static_cast<std::size_t>(detector.vortex_sizes()[0]), patch.size() + 6);
  for (const std::int32_t g : patch) EXPECT_EQ(detector.grain_label()[g], 0) << "grain " << g;
  for (std::size_t t = 0; t < triangulation.size(); ++t) {
    const auto& v = triangulation.triangles[t];
    if (patch.count(v[0]) && patch.count(v[1]) && patch.count(v[2])) {
      EXPECT_TRUE(detector.jammed()[t]) << "triangle " << t;
    }
  }
}

TEST(Vortices, UnionFindJoinsAndCountsSets) {
  UnionFind sets(6);
  EXPECT_TRUE(sets.unite(0, 1));
  EXPECT_TRUE(sets.unite(2, 3));
  EXPECT_TRUE(sets.unite(1, 3));
  EXPECT_FALSE(sets.unite(0, 2));
  EXPECT_EQ(sets.find(0), sets.find(3));
  EXPECT_NE(sets.find(0), sets.find(4));
  EXPECT_EQ(sets.set_size(2), 4);
  EXPECT_EQ(sets.set_size(5), 1);
  sets.reset(3);
  EXPECT_EQ(sets.size(), 3u);
  EXPECT_NE(sets.find(0), sets.find(1));
}

// A strip of 10 triangles over grains 0..5 (bottom) and 6..11 (top):
// T(2i) = (i, i+1, 6+i), T(2i+1) = (i+1, 7+i, 6+i).
PeriodicTriangulation strip() {
  PeriodicTriangulation triangulation;
  for (std::int32_t i = 0; i < 5; ++i) {
    triangulation.triangles.push_back({i, i + 1, 6 + i});
    triangulation.triangles.push_back({i + 1, 7 + i, 6 + i});
  }
  fill_neighbors(triangulation);
  return triangulation;
}

TEST(Vortices, ClusteringStripWithKnownAnswerAndTies) {
  const PeriodicTriangulation triangulation = strip();
  // By hand: T1 = (1,7,6) has the open top edge 7-6 opposite grain 1, shares 6-1 with
  // T0 = (0,1,6) and 1-7 with T2 = (1,2,7).
  EXPECT_EQ(triangulation.neighbors[1][0], -1);
  EXPECT_EQ(triangulation.neighbors[1][1], 0);
  EXPECT_EQ(triangulation.neighbors[1][2], 2);
  // Jammed: T0 T1 T2 (one cluster, grains 0 1 2 6 7); T4 = (2,3,8) touches T2 at grain 2 only;
  // T7 = (4,10,9) alone; T9 = (5,11,10) touches T7 at grain 10 only.
  std::vector<std::uint8_t> jammed(10, 0);
  for (const int t : {0, 1, 2, 4, 7, 9}) jammed[t] = 1;
  VortexDetector detector;
  ASSERT_EQ(detector.cluster(triangulation, jammed, 12), 4u);
  // Size 5 first; the three of size 3 by smallest grain: 2, 4, 5.
  const std::vector<std::vector<std::int32_t>> expected = {
      {0, 1, 2, 6, 7}, {2, 3, 8}, {4, 9, 10}, {5, 10, 11}};
  EXPECT_EQ(vortices_of(detector), expected);
  EXPECT_EQ(
      std::vector<std::int32_t>(detector.vortex_sizes().begin(), detector.vortex_sizes().end()),
      (std::vector<std::int32_t>{5, 3, 3, 3}));
  // Shared grains (2 and 10) are in both vortices; their primary label is the larger vortex.
  const std::vector<std::int32_t> labels = {0, 0, 0, 1, 2, 3, 0, 0, 1, 2, 2, 3};
  EXPECT_EQ(std::vector<std::int32_t>(detector.grain_label().begin(), detector.grain_label().end()),
            labels);
  const std::vector<std::int32_t> triangle_labels = {0, 0, 0, -1, 1, -1, -1, 2, -1, 3};
  EXPECT_EQ(
      std::vector<std::int32_t>(detector.triangle_label().begin(), detector.triangle_label().end()),
      triangle_labels);
  EXPECT_EQ(detector.grains_in_vortices(), 12u);
  EXPECT_EQ(detector.jammed_count(), 6u);

  // Nothing jammed: no vortex, no grain in one.
  std::vector<std::uint8_t> none(10, 0);
  EXPECT_EQ(detector.cluster(triangulation, none, 12), 0u);
  EXPECT_EQ(detector.vortex_sets().count(), 0u);
  EXPECT_EQ(detector.fraction_in_vortices(), 0.0);
}

TEST(Vortices, ClusteringEqualSizeAndEqualSmallestGrainOrderedByGrainList) {
  // A fan of six triangles F_k = (0, k, k % 6 + 1) around grain 0, listed from F4 on so that the
  // cluster found first is not the one labelled first; F4 = (0,4,5) and F1 = (0,1,2) touch only at
  // grain 0.
  PeriodicTriangulation fan;
  for (const std::int32_t k : {4, 5, 6, 1, 2, 3}) fan.triangles.push_back({0, k, k % 6 + 1});
  fill_neighbors(fan);
  const std::vector<std::uint8_t> jammed = {1, 0, 0, 1, 0, 0};  // F4 and F1
  VortexDetector detector;
  ASSERT_EQ(detector.cluster(fan, jammed, 7), 2u);
  const std::vector<std::vector<std::int32_t>> expected = {{0, 1, 2}, {0, 4, 5}};
  EXPECT_EQ(vortices_of(detector), expected);
  EXPECT_EQ(detector.grain_label()[0], 0);
  EXPECT_EQ(detector.grains_in_vortices(), 5u);
  EXPECT_DOUBLE_EQ(detector.fraction_in_vortices(), 5.0 / 7.0);
}

TEST(Vortices, ClusteringIndependentOfTriangleOrderAndVertexRotation) {
  const Lattice lattice = make_lattice(12, 10, 0, 0.0, 0.0, 1);
  std::mt19937_64 generator(3);
  std::bernoulli_distribution coin(0.45);
  std::vector<std::uint8_t> jammed(lattice.triangulation.size());
  for (auto& j : jammed) j = coin(generator);
  VortexDetector reference;
  reference.cluster(lattice.triangulation, jammed, lattice.x.size());
  ASSERT_GT(reference.vortex_count(), 3u);

  std::vector<std::size_t> order(jammed.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), generator);
  PeriodicTriangulation shuffled;
  std::vector<std::uint8_t> shuffled_jammed;
  for (const std::size_t t : order) {
    auto v = lattice.triangulation.triangles[t];
    std::rotate(v.begin(), v.begin() + t % 3, v.end());
    shuffled.triangles.push_back(v);
    shuffled_jammed.push_back(jammed[t]);
  }
  fill_neighbors(shuffled);
  VortexDetector detector;
  detector.cluster(shuffled, shuffled_jammed, lattice.x.size());
  EXPECT_EQ(vortices_of(detector), vortices_of(reference));
}

TEST(Vortices, DetectorEdgeVelocitiesAreLeesEdwardsCorrected) {
  // The streaming profile alone, continuous across the sheared boundary once corrected: the
  // relative velocity of every edge is (gamma_dot dy, 0), its normal part gamma_dot |dx dy| / r.
  const Lattice lattice = make_lattice(10, 8, 3, 0.2, 0.05, 2);
  const LeesEdwardsBox& box = lattice.box;
  std::vector<double> vx, vy(lattice.x.size(), 0.0);
  for (const double y : lattice.y) vx.push_back(streaming_velocity(box, y));
  VortexDetector detector;
  detector.detect(lattice.x, lattice.y, vx, vy, box, lattice.triangulation);
  EXPECT_EQ(detector.edge_count(), 3 * lattice.x.size());
  double sum = 0.0;
  for (std::size_t t = 0; t < lattice.triangulation.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const auto& v = lattice.triangulation.triangles[t];
      const PairSeparation s = separation(box, lattice.x[v[(k + 1) % 3]], lattice.y[v[(k + 1) % 3]],
                                          lattice.x[v[(k + 2) % 3]], lattice.y[v[(k + 2) % 3]]);
      const double expected =
          box.shear_rate * std::abs(s.dx * s.dy) / std::sqrt(s.dx * s.dx + s.dy * s.dy);
      EXPECT_NEAR(detector.edge_normal_velocity()[3 * t + k], expected, 1e-12);
      sum += expected;
    }
  }
  // Every edge fills two slots.
  EXPECT_NEAR(detector.mean_normal_velocity(), sum / (2.0 * detector.edge_count()), 1e-12);
}

TEST(Vortices, DetectorRigidPatchInsideTheCellIsOneVortex) {
  const Lattice lattice = make_lattice(24, 24, 0, 0.1, 0.08, 4);
  const Motion motion =
      rotating_patch(lattice.box, lattice.x, lattice.y, 11.3, 10.1, 3.6, 0.7, 0.5, 5);
  VortexDetector detector;
  detector.detect(lattice.x, lattice.y, motion.vx, motion.vy, lattice.box, lattice.triangulation);
  ASSERT_NO_FATAL_FAILURE(expect_patch_is_one_vortex(detector, motion, lattice.triangulation));
}

TEST(Vortices, DetectorRigidPatchAcrossTheShearedBoundaryIsOneVortex) {
  // Offset of 5 spacings, gamma_dot H ~ 2 (4 times the noise): the patch straddles both the
  // sheared y boundary and the x boundary.
  const Lattice lattice = make_lattice(24, 24, 5, 0.1, 0.08, 6);
  const LeesEdwardsBox& box = lattice.box;
  const Motion motion =
      rotating_patch(box, lattice.x, lattice.y, 0.4, box.height - 0.3, 3.6, 0.7, 0.5, 7);
  std::set<int> images;
  for (const std::int32_t g : motion.patch) {
    images.insert(separation(box, 0.4, box.height - 0.3, lattice.x[g], lattice.y[g]).image);
  }
  ASSERT_EQ(images.size(), 2u) << "the patch must straddle the sheared boundary";
  VortexDetector detector;
  detector.detect(lattice.x, lattice.y, motion.vx, motion.vy, box, lattice.triangulation);
  ASSERT_NO_FATAL_FAILURE(expect_patch_is_one_vortex(detector, motion, lattice.triangulation));

  // Control: ignoring the boundary's velocity jump breaks the patch along the boundary.
  LeesEdwardsBox uncorrected = box;
  uncorrected.shear_rate = 0.0;
  VortexDetector wrong;
  wrong.detect(lattice.x, lattice.y, motion.vx, motion.vy, uncorrected, lattice.triangulation);
  const std::set<std::int32_t> patch(motion.patch.begin(), motion.patch.end());
  for (std::size_t v = 0; v < wrong.vortex_count(); ++v) {
    const auto grains = wrong.vortex_grains(v);
    const auto inside = std::count_if(grains.begin(), grains.end(),
                                      [&](std::int32_t g) { return patch.count(g) > 0; });
    EXPECT_LT(static_cast<std::size_t>(inside), patch.size());
  }
}

TEST(Vortices, DetectorReusesItsBuffersAcrossSnapshots) {
  const Lattice lattice = make_lattice(20, 20, 2, 0.1, 0.05, 8);
  VortexDetector detector;
  const Motion first =
      rotating_patch(lattice.box, lattice.x, lattice.y, 5.0, 5.0, 3.0, 0.5, 0.5, 9);
  detector.detect(lattice.x, lattice.y, first.vx, first.vy, lattice.box, lattice.triangulation);
  const auto copy = vortices_of(detector);
  const std::int32_t* grains = detector.vortex_sets().grains.data();
  const std::int32_t* offsets = detector.vortex_sets().offsets.data();
  const Motion second =
      rotating_patch(lattice.box, lattice.x, lattice.y, 12.0, 3.0, 4.0, 0.5, 0.5, 10);
  detector.detect(lattice.x, lattice.y, second.vx, second.vy, lattice.box, lattice.triangulation);
  EXPECT_EQ(detector.vortex_sets().grains.data(), grains);
  EXPECT_EQ(detector.vortex_sets().offsets.data(), offsets);
  detector.detect(lattice.x, lattice.y, first.vx, first.vy, lattice.box, lattice.triangulation);
  EXPECT_EQ(vortices_of(detector), copy);  // no state leaks from one snapshot into the next
}

TEST(Vortices, DetectorRejectsInconsistentInput) {
  const Lattice lattice = make_lattice(8, 6, 0, 0.0, 0.0, 1);
  const std::vector<double> v(lattice.x.size(), 0.0), short_v(3, 0.0);
  VortexDetector detector;
  EXPECT_THROW(
      detector.detect(lattice.x, lattice.y, short_v, v, lattice.box, lattice.triangulation),
      std::invalid_argument);
  PeriodicTriangulation broken = lattice.triangulation;
  broken.triangles[0][0] = static_cast<std::int32_t>(lattice.x.size());
  EXPECT_THROW(detector.detect(lattice.x, lattice.y, v, v, lattice.box, broken),
               std::invalid_argument);
}

TEST(Vortices, StatisticsAccumulatesAndRoundTrips) {
  VortexDetector detector;
  VortexStatistics statistics;
  std::vector<std::uint8_t> jammed(10, 0);
  for (const int t : {0, 1, 2, 4, 7, 9}) jammed[t] = 1;
  detector.cluster(strip(), jammed, 12);  // sizes 5 3 3 3, 12 of 12 grains
  statistics.add(detector);
  std::vector<std::uint8_t> one(10, 0);
  one[3] = 1;
  detector.cluster(strip(), one, 12);  // one vortex of 3, 3 of 12 grains
  statistics.add(detector);
  EXPECT_EQ(statistics.snapshots(), 2);
  EXPECT_DOUBLE_EQ(statistics.mean_vortex_count(), 2.5);
  EXPECT_DOUBLE_EQ(statistics.mean_fraction_in_vortices(), 15.0 / 24.0);
  EXPECT_DOUBLE_EQ(statistics.mean_vortex_size(), 17.0 / 5.0);
  EXPECT_EQ(std::vector<std::int64_t>(statistics.size_histogram().begin(),
                                      statistics.size_histogram().end()),
            (std::vector<std::int64_t>{0, 0, 0, 4, 0, 1}));
  io::CheckpointData data;
  SavingArchive saving(data);
  statistics.visit(saving, "vortices/");
  VortexStatistics restored;
  LoadingArchive loading(data, "checkpoint.h5");
  restored.visit(loading, "vortices/");
  EXPECT_EQ(restored.mean_vortex_size(), statistics.mean_vortex_size());
  EXPECT_EQ(restored.mean_fraction_in_vortices(), statistics.mean_fraction_in_vortices());
  EXPECT_EQ(restored.size_histogram().size(), statistics.size_histogram().size());
}

#ifdef SHEARCELL_TEST_HAS_DELAUNAY
// A disordered dense packing: a lattice shaken by up to 0.3 spacings, in a cell with an arbitrary
// (non-lattice) offset, triangulated by PeriodicDelaunay.
TEST(Vortices, DetectorWithDelaunayRigidPatchAcrossTheShearedBoundaryIsOneVortex) {
  const Lattice lattice = make_lattice(30, 30, 0, 0.0, 0.3, 11);
  LeesEdwardsBox box = lattice.box;
  box.offset = 7.37;
  box.shear_rate = 0.08;
  std::vector<double> x = lattice.x, y = lattice.y;
  for (std::size_t g = 0; g < x.size(); ++g) {  // keep the shaken grains inside the cell
    y[g] = std::clamp(y[g], 1e-9, box.height * (1.0 - 1e-12));
  }
  PeriodicDelaunay delaunay;
  const PeriodicTriangulation& triangulation = delaunay.triangulate(x, y, box);
  ASSERT_EQ(triangulation.size(), 2 * x.size());
  for (const auto& [cx, cy] : {std::pair{13.1, 12.7}, std::pair{29.6, box.height - 0.2}}) {
    const Motion motion = rotating_patch(box, x, y, cx, cy, 3.6, 0.6, 0.5, 12);
    std::set<int> images;
    for (const std::int32_t g : motion.patch)
      images.insert(separation(box, cx, cy, x[g], y[g]).image);
    EXPECT_EQ(images.size(), cy > box.height - 1.0 ? 2u : 1u) << "second patch straddles y = H";
    VortexDetector detector;
    detector.detect(x, y, motion.vx, motion.vy, box, triangulation);
    EXPECT_EQ(detector.edge_count(), 3 * x.size());
    ASSERT_NO_FATAL_FAILURE(expect_patch_is_one_vortex(detector, motion, triangulation));
  }
}
#endif

}  // namespace
}  // namespace shearcell
