// PeriodicDelaunay::update, the frame-to-frame repair by edge flips: on every frame of sheared
// sequences (random points, dense jittered lattices, cocircular square lattices, grains on and
// crossing the cell's edges, offsets wrapping past L, tiny and large frame spacings) the result
// has exactly the triangles, with their periodic images, and so the edge set, of a fresh
// triangulation of the same frame, and satisfies the torus invariants.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/delaunay.h"
#include "tests/delaunay_test_support.h"

namespace shearcell {
namespace {

using test_support::expect_torus_triangulation;
using test_support::jittered_lattice;
using test_support::Points;

// A triangle as (grain, i, j) of its corners, rotated to start at the corner of smallest
// (grain, j, i) and translated so that corner is the real grain.
using ImageTriangle = std::array<std::int32_t, 9>;
// An edge as (grain, grain', i' - i, j' - j) from its end of smaller (grain, j, i).
using ImageEdge = std::array<std::int32_t, 4>;

std::tuple<int, int, int> key(const PeriodicImage& v) {
  return {v.grain, v.j, v.i};
}

ImageTriangle image_triangle(const PeriodicDelaunay& dt, std::size_t t) {
  std::array<PeriodicImage, 3> c = {dt.corner(t, 0), dt.corner(t, 1), dt.corner(t, 2)};
  int first = 0;
  for (int k = 1; k < 3; ++k) {
    if (key(c[k]) < key(c[first])) first = k;
  }
  ImageTriangle out;
  for (int k = 0; k < 3; ++k) {
    const PeriodicImage& v = c[(first + k) % 3];
    out[3 * k] = v.grain;
    out[3 * k + 1] = v.i - c[first].i;
    out[3 * k + 2] = v.j - c[first].j;
  }
  return out;
}

std::vector<ImageTriangle> image_triangles(const PeriodicDelaunay& dt) {
  std::vector<ImageTriangle> out;
  for (std::size_t t = 0; t < dt.result().size(); ++t) out.push_back(image_triangle(dt, t));
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<ImageEdge> image_edges(const PeriodicDelaunay& dt) {
  std::vector<ImageEdge> out;
  for (std::size_t t = 0; t < dt.result().size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      PeriodicImage a = dt.corner(t, k), b = dt.corner(t, (k + 1) % 3);
      if (key(b) < key(a)) std::swap(a, b);
      out.push_back({a.grain, b.grain, b.i - a.i, b.j - a.j});
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Each triangle's neighbours as grain triples, so the adjacency is compared too.
std::vector<std::array<std::int32_t, 12>> adjacency(const PeriodicTriangulation& tri) {
  const auto rotated = [&](std::int32_t t, int from) {
    const auto& v = tri.triangles[t];
    return std::array<std::int32_t, 3>{v[from], v[(from + 1) % 3], v[(from + 2) % 3]};
  };
  const auto smallest = [&](std::int32_t t) {
    const auto& v = tri.triangles[t];
    return static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
  };
  std::vector<std::array<std::int32_t, 12>> out;
  for (std::size_t t = 0; t < tri.size(); ++t) {
    const auto self = static_cast<std::int32_t>(t);
    const int first = smallest(self);
    std::array<std::int32_t, 12> entry{};
    const auto own = rotated(self, first);
    std::copy(own.begin(), own.end(), entry.begin());
    for (int k = 0; k < 3; ++k) {
      const std::int32_t u = tri.neighbors[t][(first + k) % 3];
      const auto across = rotated(u, smallest(u));
      std::copy(across.begin(), across.end(), entry.begin() + 3 + 3 * k);
    }
    out.push_back(entry);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The updated object's frame against a fresh triangulation of the same points.
void expect_same_as_fresh(const PeriodicDelaunay& updated, const Points& p,
                          const LeesEdwardsBox& box, bool invariants) {
  PeriodicDelaunay fresh;
  fresh.triangulate(p.x, p.y, box);
  ASSERT_EQ(updated.result().size(), fresh.result().size());
  EXPECT_EQ(image_edges(updated), image_edges(fresh));
  EXPECT_EQ(image_triangles(updated), image_triangles(fresh));
  EXPECT_EQ(adjacency(updated.result()), adjacency(fresh.result()));
  if (invariants) {
    ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(updated.result(), p, box));
  }
}

// One frame later by `strain`: the affine shear x += strain (y - H / 2), the offset by strain H
// (kept in [0, L)), a Gaussian fluctuation of `noise` per axis, and every grain wrapped back as the
// engine does.
void advance(Points& p, LeesEdwardsBox& box, double strain, double noise, std::mt19937_64& rng) {
  std::normal_distribution<double> fluctuation(0.0, 1.0);
  box.offset += strain * box.height;
  box.offset -= box.length * std::floor(box.offset / box.length);
  if (box.offset >= box.length) box.offset = 0.0;
  for (std::size_t g = 0; g < p.size(); ++g) {
    double x = p.x[g] + strain * (p.y[g] - 0.5 * box.height);
    double y = p.y[g];
    if (noise > 0.0) {
      x += noise * fluctuation(rng);
      y += noise * fluctuation(rng);
    }
    double vx = 0.0;
    wrap_into_cell(box, x, y, vx);
    p.x[g] = x;
    p.y[g] = y;
  }
}

struct SequenceCounts {
  int fallbacks = 0;
  std::size_t flips = 0;
};

// `frames` frames after a first one, each compared with a fresh triangulation.
SequenceCounts run_sequence(Points p, LeesEdwardsBox box, int frames, double strain, double noise,
                            unsigned seed, bool invariants) {
  std::mt19937_64 rng(seed);
  PeriodicDelaunay dt;
  SequenceCounts counts;
  EXPECT_TRUE(dt.update(p.x, p.y, box));  // the first frame is triangulated
  for (int f = 0; f < frames; ++f) {
    SCOPED_TRACE(f);
    advance(p, box, strain, noise, rng);
    const bool fell_back = dt.update(p.x, p.y, box);
    counts.fallbacks += fell_back;
    counts.flips += dt.flips();
    expect_same_as_fresh(dt, p, box, invariants);
    if (::testing::Test::HasFatalFailure()) return counts;
  }
  return counts;
}

TEST(DelaunayRepair, RandomPointsShearedFrames) {
  const LeesEdwardsBox box{40.0, 30.0, 0.37 * 40.0, 0.0};
  const Points p = test_support::uniform_points(1200, box.length, box.height, 31);
  for (const double strain : {0.001, 0.01}) {
    SCOPED_TRACE(strain);
    const SequenceCounts c = run_sequence(p, box, 12, strain, 0.5 * strain, 32, true);
    EXPECT_EQ(c.fallbacks, 0);  // random points: triangles are fat enough for these steps
    EXPECT_GT(c.flips, 0u);
  }
}

TEST(DelaunayRepair, DenseShearedPackingManyFrames) {
  // 0.01 strain apart, fluctuations of 0.01 d: the frames of the benchmark, on 2,400 grains;
  // 120 frames carry the offset past L and many grains across every edge.
  LeesEdwardsBox box;
  const Points p = jittered_lattice(60, 40, 1.0, 0.2, 33, box);
  box.offset = 0.9 * box.length;
  const SequenceCounts c = run_sequence(p, box, 120, 0.01, 0.01, 34, false);
  EXPECT_EQ(c.fallbacks, 0);
  EXPECT_GT(c.flips, 120u);
}

TEST(DelaunayRepair, DenseShearedPackingInvariants) {
  LeesEdwardsBox box;
  const Points p = jittered_lattice(30, 24, 1.0, 0.2, 35, box);
  box.offset = 0.37 * box.length;
  for (const double strain : {1e-9, 0.001, 0.01, 0.03}) {
    SCOPED_TRACE(strain);
    const SequenceCounts counts = run_sequence(p, box, 8, strain, strain, 36, true);
    // Moves far below a spacing invert no triangle: every frame is a repair, not a rebuild.
    if (strain <= 0.001) EXPECT_EQ(counts.fallbacks, 0);
  }
}

TEST(DelaunayRepair, LargeStepsFallBackOrFlipALotAndStillMatch) {
  // An affine shear keeps every triangle counter-clockwise however large, so steps of 0.5 strain
  // are repaired by many flips; 2 strain moves the offset by more than L / 2 (its wrap is then
  // misread) and fluctuations of a grain spacing invert triangles: those must rebuild.
  LeesEdwardsBox box;
  const Points p = jittered_lattice(30, 24, 1.0, 0.2, 37, box);
  box.offset = 0.2 * box.length;
  const SequenceCounts sheared = run_sequence(p, box, 4, 0.5, 0.0, 38, true);
  EXPECT_EQ(sheared.fallbacks, 0);
  EXPECT_GT(sheared.flips, p.size());
  const SequenceCounts far = run_sequence(p, box, 4, 2.0, 0.0, 38, true);
  EXPECT_EQ(far.fallbacks, 4);
  const SequenceCounts noisy = run_sequence(p, box, 4, 0.0, 1.0, 39, true);
  EXPECT_EQ(noisy.fallbacks, 4);
}

TEST(DelaunayRepair, TinyStepsNeedNoFlip) {
  LeesEdwardsBox box;
  const Points p = jittered_lattice(30, 24, 1.0, 0.2, 40, box);
  box.offset = 0.37 * box.length;
  const SequenceCounts c = run_sequence(p, box, 5, 1e-12, 0.0, 41, false);
  EXPECT_EQ(c.fallbacks, 0);
  EXPECT_EQ(c.flips, 0u);
}

TEST(DelaunayRepair, CocircularSquareLatticeShearedAndBack) {
  // Every unit square is cocircular at zero shear: the repair has to break each tie as the rebuild
  // does. The lattice is sheared affinely by +-0.01 (no ties) and brought back (all ties), at
  // integer and fractional offsets, and translated rigidly by dyadic steps (ties kept).
  for (const double offset : {0.0, 7.0, 0.37 * 30.0, 0.5}) {
    SCOPED_TRACE(offset);
    LeesEdwardsBox box{30.0, 24.0, offset, 0.0};
    Points lattice;
    for (int i = 0; i < 30; ++i) {
      for (int j = 0; j < 24; ++j) lattice.add(i + 0.25, j + 0.25);
    }
    PeriodicDelaunay dt;
    dt.update(lattice.x, lattice.y, box);
    int repaired = 0;
    const std::array<double, 6> shears = {0.01, 0.0, -0.01, 0.0, 0.02, 0.0};
    for (std::size_t f = 0; f < shears.size(); ++f) {
      SCOPED_TRACE(f);
      Points p = lattice;
      for (std::size_t g = 0; g < p.size(); ++g) {
        // A pure displacement field x += s (y - 12) (the offset stays: the images at the edges
        // are not sheared, so the rows next to them are not cocircular with their images).
        double x = p.x[g] + shears[f] * (p.y[g] - 12.0), y = p.y[g], vx = 0.0;
        wrap_into_cell(box, x, y, vx);
        p.x[g] = x;
        p.y[g] = y;
      }
      repaired += !dt.update(p.x, p.y, box);
      ASSERT_NO_FATAL_FAILURE(expect_same_as_fresh(dt, p, box, true));
    }
    for (int step = 1; step <= 4; ++step) {
      SCOPED_TRACE(step);
      Points p = lattice;
      for (std::size_t g = 0; g < p.size(); ++g) {
        double x = p.x[g] + 0.125 * step, y = p.y[g] + 0.0625 * step, vx = 0.0;
        wrap_into_cell(box, x, y, vx);
        p.x[g] = x;
        p.y[g] = y;
      }
      repaired += !dt.update(p.x, p.y, box);
      ASSERT_NO_FATAL_FAILURE(expect_same_as_fresh(dt, p, box, true));
    }
    EXPECT_GT(repaired, 0);
  }
}

TEST(DelaunayRepair, CocircularLatticeWithOffsetSteps) {
  // An unsheared square lattice whose offset moves by quarter spacings: the rows meeting across the
  // top edge go from cocircular (integer offset) to not and back.
  LeesEdwardsBox box{20.0, 16.0, 3.0, 0.0};
  Points p;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 16; ++j) p.add(i + 0.5, j + 0.5);
  }
  PeriodicDelaunay dt;
  dt.update(p.x, p.y, box);
  int repaired = 0;
  for (int step = 1; step <= 12; ++step) {
    SCOPED_TRACE(step);
    box.offset = std::fmod(3.0 + 0.25 * step, box.length);
    repaired += !dt.update(p.x, p.y, box);
    ASSERT_NO_FATAL_FAILURE(expect_same_as_fresh(dt, p, box, true));
  }
  EXPECT_GT(repaired, 0);
}

TEST(DelaunayRepair, TriangularLatticeSheared) {
  LeesEdwardsBox box;
  const Points p = jittered_lattice(24, 20, 1.0, 0.0, 42, box);
  box.offset = 0.5 * box.length;
  // An affine shear keeps every triangle counter-clockwise: repaired by flips on every frame.
  const SequenceCounts counts = run_sequence(p, box, 10, 0.02, 0.0, 43, true);
  EXPECT_EQ(counts.fallbacks, 0);
}

TEST(DelaunayRepair, GrainsOnAndAcrossTheCellEdges) {
  // Grains exactly on the four edges and a corner, moving along and across them: every frame has
  // grains whose images change.
  const LeesEdwardsBox box{30.0, 20.0, 0.37 * 30.0, 0.0};
  Points p = test_support::uniform_points(600, box.length, box.height, 44);
  std::mt19937_64 rng(45);
  std::uniform_real_distribution<double> along(0.0, 1.0);
  p.add(0.0, 0.0);
  for (int k = 0; k < 10; ++k) {
    p.add(0.0, box.height * along(rng));
    p.add(box.length, box.height * along(rng));
    p.add(box.length * along(rng), 0.0);
    p.add(box.length * along(rng), box.height);
  }
  PeriodicDelaunay dt;
  dt.update(p.x, p.y, box);
  int repaired = 0;
  LeesEdwardsBox moving = box;
  for (int f = 1; f <= 8; ++f) {
    SCOPED_TRACE(f);
    Points q = p;
    // Alternately nudge every edge grain out of the cell (it wraps) and back onto its edge.
    for (std::size_t g = 600; g < q.size(); ++g) {
      double x = q.x[g], y = q.y[g];
      const double nudge = f % 2 == 1 ? -1e-3 : 0.0;
      if (x == 0.0) x += nudge;
      if (x == box.length) x -= nudge;
      if (y == 0.0) y += nudge;
      if (y == box.height) y -= nudge;
      double vx = 0.0;
      wrap_into_cell(moving, x, y, vx);
      q.x[g] = x;
      q.y[g] = y;
    }
    repaired += !dt.update(q.x, q.y, moving);
    ASSERT_NO_FATAL_FAILURE(expect_same_as_fresh(dt, q, moving, true));
  }
  EXPECT_GT(repaired, 0);
}

TEST(DelaunayRepair, FewGrains) {
  // A handful of grains: stars that meet themselves across the cell; the repair may fall back, the
  // result must still be the fresh one's.
  for (const std::size_t n : {3, 5, 12, 40}) {
    SCOPED_TRACE(n);
    const LeesEdwardsBox box{10.0, 7.0, 3.7, 0.0};
    Points p = test_support::uniform_points(n, box.length, box.height, static_cast<unsigned>(n));
    std::mt19937_64 rng(46);
    PeriodicDelaunay dt;
    LeesEdwardsBox moving = box;
    dt.update(p.x, p.y, moving);
    for (int f = 0; f < 6; ++f) {
      SCOPED_TRACE(f);
      advance(p, moving, 0.01, 0.02, rng);
      dt.update(p.x, p.y, moving);
      PeriodicDelaunay fresh;
      fresh.triangulate(p.x, p.y, moving);
      EXPECT_EQ(image_triangles(dt), image_triangles(fresh));
    }
  }
}

TEST(DelaunayRepair, TriangulateInBetweenAndOtherSizes) {
  // triangulate() between updates, and a frame of another size, make the next update rebuild.
  LeesEdwardsBox box;
  Points p = jittered_lattice(20, 16, 1.0, 0.2, 47, box);
  PeriodicDelaunay dt;
  EXPECT_TRUE(dt.update(p.x, p.y, box));
  std::mt19937_64 rng(48);
  advance(p, box, 0.01, 0.01, rng);
  EXPECT_FALSE(dt.update(p.x, p.y, box));
  dt.triangulate(p.x, p.y, box);
  advance(p, box, 0.01, 0.01, rng);
  EXPECT_TRUE(dt.update(p.x, p.y, box));
  expect_same_as_fresh(dt, p, box, false);
  LeesEdwardsBox other_box;
  const Points other = jittered_lattice(20, 15, 1.0, 0.2, 49, other_box);
  EXPECT_TRUE(dt.update(other.x, other.y, other_box));
  expect_same_as_fresh(dt, other, other_box, false);
}

}  // namespace
}  // namespace shearcell
