// Delaunay2D and PeriodicDelaunay: validity and the empty-circle property on random, clustered and
// degenerate sets; the torus invariants (2N triangles, 3N edges each shared by two triangles, areas
// summing to L H) on sheared Lees–Edwards frames; buffer reuse without allocation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <new>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "kernels/lees_edwards.h"
#include "kernels/predicates.h"
#include "src/analysis/delaunay.h"
#include "tests/delaunay_test_support.h"
#include "ulp_nudge.h"

// Counts every allocation of this executable, so a test can show a reused frame makes none.
namespace {
std::atomic<long> g_allocations{0};
}
// GCC's -Wmismatched-new-delete misfires on replacement operators built on malloc and free.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
// Over-aligned types (the 64-byte triangle records) come through the aligned forms.
void* operator new(std::size_t size, std::align_val_t alignment) {
  ++g_allocations;
  const auto a = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace shearcell {
namespace {

using predicates::incircle;
using predicates::orient2d;
using test_support::expect_torus_triangulation;
using test_support::jittered_lattice;
using test_support::Points;
using test_support::uniform_points;

Points clustered_points(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> centre(0.0, 100.0);
  std::normal_distribution<double> spread(0.0, 1.0);
  Points p;
  std::vector<Point2> centres(8);
  for (Point2& c : centres) c = {centre(rng), centre(rng)};
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 c = centres[i % centres.size()];
    const double scale = (i % 3 == 0) ? 1e-3 : 0.5;  // some clusters very tight
    p.add(c.x + scale * spread(rng), c.y + scale * spread(rng));
  }
  return p;
}

// Checks that the planar output is a triangulation of the convex hull of the distinct points and
// that no point lies strictly inside any triangle's circumcircle (exact predicates).
void expect_planar_delaunay(const Delaunay2D& dt, const Points& p) {
  const auto& triangles = dt.triangles();
  const auto& neighbors = dt.neighbors();
  const std::size_t distinct = p.size() - dt.duplicates().size();
  std::vector<char> used(p.size(), 0);
  std::size_t hull_edges = 0;
  double area = 0.0, hull_area = 0.0;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const auto& v = triangles[t];
    ASSERT_GT(orient2d(p[v[0]], p[v[1]], p[v[2]]), 0.0) << "triangle " << t << " not CCW";
    area += 0.5 * orient2d(p[v[0]], p[v[1]], p[v[2]]);
    for (int k = 0; k < 3; ++k) {
      used[v[k]] = 1;
      const std::int32_t a = v[(k + 1) % 3], b = v[(k + 2) % 3];
      const std::int32_t u = neighbors[t][k];
      if (u < 0) {
        ++hull_edges;
        // Relative to point 0 (the shoelace sum is translation invariant), so that sets far
        // from the origin do not cancel away their area.
        hull_area +=
            0.5 * ((p.x[a] - p.x[0]) * (p.y[b] - p.y[0]) - (p.x[b] - p.x[0]) * (p.y[a] - p.y[0]));
        for (std::size_t q = 0; q < p.size(); ++q) {
          ASSERT_GE(orient2d(p[a], p[b], p[q]), 0.0) << "hull edge with a point beyond it";
        }
        continue;
      }
      int back = -1;
      for (int m = 0; m < 3; ++m) {
        if (neighbors[u][m] == static_cast<std::int32_t>(t)) back = m;
      }
      ASSERT_GE(back, 0) << "neighbour relation not symmetric";
      EXPECT_EQ(triangles[u][(back + 1) % 3], b);
      EXPECT_EQ(triangles[u][(back + 2) % 3], a);
    }
  }
  for (const auto& d : dt.duplicates()) {
    EXPECT_EQ(p.x[d[0]], p.x[d[1]]);
    EXPECT_EQ(p.y[d[0]], p.y[d[1]]);
    EXPECT_FALSE(used[d[0]]);
  }
  EXPECT_EQ(static_cast<std::size_t>(std::count(used.begin(), used.end(), 1)), distinct);
  // Euler for a triangulated polygon whose boundary has h edges: T = 2 n - h - 2.
  EXPECT_EQ(triangles.size(), 2 * distinct - hull_edges - 2);
  EXPECT_NEAR(area, hull_area, 1e-9 * hull_area);
  for (const auto& v : triangles) {
    for (std::size_t q = 0; q < p.size(); ++q) {
      ASSERT_LE(incircle(p[v[0]], p[v[1]], p[v[2]], p[q]), 0.0) << "point inside a circumcircle";
    }
  }
}

TEST(Delaunay, PlaneRandomPoints) {
  const Points p = uniform_points(2000, 1.0, 1.0, 1);
  Delaunay2D dt;
  dt.triangulate(p.x, p.y);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, p));
}

TEST(Delaunay, PlaneClusteredPoints) {
  const Points p = clustered_points(2000, 2);
  Delaunay2D dt;
  dt.triangulate(p.x, p.y);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, p));
}

TEST(Delaunay, PlaneSquareLatticeIsCocircularEverywhere) {
  Points p;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) p.add(i, j);
  }
  // A shuffled input order, so ties meet the triangulation in no particular sequence.
  std::vector<std::size_t> perm(p.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), std::mt19937_64(3));
  Points shuffled;
  for (const std::size_t i : perm) shuffled.add(p.x[i], p.y[i]);
  Delaunay2D dt;
  dt.triangulate(shuffled.x, shuffled.y);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, shuffled));
  EXPECT_EQ(dt.triangles().size(), 2u * 39 * 39);  // every unit square split in two
}

TEST(Delaunay, PlaneCocircularLatticePointsAndCentre) {
  // All 180 integer points on x^2 + y^2 = 5525^2, plus the centre and a few inside.
  Points p;
  const long r = 5525;
  for (long x = -r; x <= r; ++x) {
    const long y2 = r * r - x * x;
    const long y = std::lround(std::sqrt(static_cast<double>(y2)));
    if (y * y != y2) continue;
    p.add(x, y);
    if (y != 0) p.add(x, -y);
  }
  ASSERT_EQ(p.size(), 180u);
  p.add(0, 0);
  p.add(1000, 0);
  p.add(-1000, 0);  // collinear with the centre
  Delaunay2D dt;
  dt.triangulate(p.x, p.y);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, p));
}

TEST(Delaunay, PlaneThousandsOfCocircularPointsAroundTheirCentre) {
  // The 2916 integer points on x^2 + y^2 = r^2, r = 5 13 17 29 37 41, and the centre: every
  // triangle of the circle's points has the centre strictly inside its circumcircle, so the
  // centre's cavity holds every triangle made before it (well over a thousand: the search's
  // scratch arrays must grow, twice), and every other insertion is an exact four-point tie.
  const long r = 5L * 13 * 17 * 29 * 37 * 41;
  Points p;
  long y = r;
  for (long x = 0; x <= r; ++x) {
    while (x * x + y * y > r * r) --y;
    if (x * x + y * y != r * r) continue;
    // One quadrant, mirrored into the other three without counting the axes twice.
    p.add(x, y);
    if (x != 0) p.add(-x, y);
    if (y != 0) p.add(x, -y);
    if (x != 0 && y != 0) p.add(-x, -y);
  }
  ASSERT_EQ(p.size(), 2916u);
  p.add(0, 0);
  Delaunay2D dt;
  dt.triangulate(p.x, p.y);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, p));
  EXPECT_EQ(dt.triangles().size(), p.size() - 1);  // a fan of the polygon around the centre
}

// Rings of points a few ulps off concentric circles, far from the origin, with their centre:
// nearly every in-circle test of a ring's points is near-cocircular, so the prepared circle filter
// must abstain and the exact stage decide.
Points rings_off_by_ulps(double offset, double radius, unsigned seed) {
  shearcell::test_support::UlpNudge nudge(seed);
  Points p;
  for (int ring = 1; ring <= 3; ++ring) {
    for (int k = 0; k < 240; ++k) {
      const double t = 2.0 * M_PI * k / 240.0;
      p.add(nudge(offset + ring * radius * std::cos(t)),
            nudge(offset + ring * radius * std::sin(t)));
    }
  }
  p.add(offset, offset);
  return p;
}

TEST(Delaunay, PlanePointsAFewUlpsOffCirclesFarFromTheOrigin) {
  for (const double offset : {0.0, 1e6 + 0.25, -3.5e7}) {
    for (const double radius : {1e-3, 1.0, 100.0}) {
      const Points p = rings_off_by_ulps(offset, radius, 11);
      Delaunay2D dt;
      dt.triangulate(p.x, p.y);
      ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, p)) << offset << " " << radius;
    }
  }
}

std::set<std::pair<std::int32_t, std::int32_t>> edge_set(const Delaunay2D& dt) {
  std::set<std::pair<std::int32_t, std::int32_t>> edges;
  for (const auto& t : dt.triangles()) {
    for (int k = 0; k < 3; ++k) {
      edges.insert({std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])});
    }
  }
  return edges;
}

// Scaling by a power of two changes no predicate's sign, so the triangulation must not change,
// from tiny triangles to huge ones (beyond 2^200 the prepared filter certifies nothing and every
// in-circle test is exact).
TEST(Delaunay, PlaneSameTriangulationAtTinyAndHugeScales) {
  Points base = clustered_points(600, 12);
  const Points lattice = rings_off_by_ulps(0.5, 0.01, 13);
  for (std::size_t i = 0; i < lattice.size(); ++i) base.add(lattice.x[i], lattice.y[i]);
  Delaunay2D reference;
  reference.triangulate(base.x, base.y);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(reference, base));
  const auto expected = edge_set(reference);
  for (const double scale : {0x1p-100, 0x1p-30, 0x1p40, 0x1p180, 0x1p210}) {
    Points scaled;
    for (std::size_t i = 0; i < base.size(); ++i) scaled.add(base.x[i] * scale, base.y[i] * scale);
    Delaunay2D dt;
    dt.triangulate(scaled.x, scaled.y);
    EXPECT_TRUE(edge_set(dt) == expected) << scale;
  }
}

TEST(Delaunay, PlaneCollinearRowsAndDuplicates) {
  Points p;
  for (int row = 0; row < 5; ++row) {
    for (int i = 0; i < 50; ++i)
      p.add(0.1 * i, 0.1 * (row == 2 ? 3 : row));  // rows 2 and 3 coincide
  }
  p.add(0.5, 0.1);  // a duplicate
  Delaunay2D dt;
  dt.triangulate(p.x, p.y);
  EXPECT_EQ(dt.duplicates().size(), 51u);
  ASSERT_NO_FATAL_FAILURE(expect_planar_delaunay(dt, p));

  Points line;
  for (int i = 0; i < 20; ++i) line.add(i, 2 * i);
  dt.triangulate(line.x, line.y);
  EXPECT_TRUE(dt.triangles().empty());
}

// ----- periodic --------------------------------------------------------------------------------

// The kept triangles' areas from the extended points themselves (valid for any N).
double extended_area(const PeriodicDelaunay& dt) {
  double area = 0.0;
  for (const auto& v : dt.extended_triangles()) {
    area += 0.5 * orient2d(dt.extended_points()[v[0]], dt.extended_points()[v[1]],
                           dt.extended_points()[v[2]]);
  }
  return area;
}

// Each triangle rotated to start at its smallest vertex, with its neighbours written the same way:
// a description independent of the order of the triangles.
std::vector<std::array<std::int32_t, 12>> canonical(const PeriodicTriangulation& tri) {
  const auto rotated = [&](std::size_t t) {
    const auto& v = tri.triangles[t];
    const int first = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
    return std::array<std::int32_t, 3>{v[first], v[(first + 1) % 3], v[(first + 2) % 3]};
  };
  std::vector<std::array<std::int32_t, 12>> out;
  for (std::size_t t = 0; t < tri.size(); ++t) {
    const auto& v = tri.triangles[t];
    const int first = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
    std::array<std::int32_t, 12> entry{};
    for (int k = 0; k < 3; ++k) {
      entry[k] = v[(first + k) % 3];
      const auto across = rotated(tri.neighbors[t][(first + k) % 3]);
      for (int m = 0; m < 3; ++m) entry[3 + 3 * k + m] = across[m];
    }
    out.push_back(entry);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Delaunay, PeriodicRandomSquareBoxUnsheared) {
  const LeesEdwardsBox box{40.0, 40.0, 0.0, 0.0};
  const Points p = uniform_points(1500, box.length, box.height, 4);
  PeriodicDelaunay dt;
  ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(dt.triangulate(p.x, p.y, box), p, box));
}

TEST(Delaunay, PeriodicRandomShearedBoxes) {
  for (const double shear_fraction : {0.37, 0.5, 0.999}) {
    SCOPED_TRACE(shear_fraction);
    const LeesEdwardsBox box{60.0, 25.0, shear_fraction * 60.0, 0.1};
    const Points p = uniform_points(1500, box.length, box.height, 5);
    PeriodicDelaunay dt;
    ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(dt.triangulate(p.x, p.y, box), p, box));
  }
}

TEST(Delaunay, PeriodicDenseShearedPacking) {
  LeesEdwardsBox box;
  const Points p = jittered_lattice(50, 40, 1.0, 0.2, 6, box);
  box.offset = 0.37 * box.length;
  PeriodicDelaunay dt;
  ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(dt.triangulate(p.x, p.y, box), p, box));
  EXPECT_LT(dt.margin(), 3.0);  // a dense packing needs a thin ghost layer
  EXPECT_GT(dt.extended_points().size(), p.size());
}

TEST(Delaunay, PeriodicGrainsExactlyOnTheCellEdges) {
  const LeesEdwardsBox box{30.0, 20.0, 0.37 * 30.0, 0.0};
  Points p = uniform_points(600, box.length, box.height, 7);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> along(0.0, 1.0);
  p.add(0.0, 0.0);  // a corner
  for (int k = 0; k < 10; ++k) {
    p.add(0.0, box.height * along(rng));
    p.add(box.length, box.height * along(rng));
    p.add(box.length * along(rng), 0.0);
    p.add(box.length * along(rng), box.height);
  }
  PeriodicDelaunay dt;
  ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(dt.triangulate(p.x, p.y, box), p, box));
}

TEST(Delaunay, PeriodicSquareLatticeWithIntegerAndFractionalOffsets) {
  // Every unit square is cocircular; with a fractional offset the rows meeting across the top
  // edge are shifted and their images round, so only exact predicates on exact images keep the
  // translates consistent.
  for (const double offset : {0.0, 7.0, 0.37 * 30.0, 0.5}) {
    SCOPED_TRACE(offset);
    const LeesEdwardsBox box{30.0, 24.0, offset, 0.0};
    Points p;
    for (int i = 0; i < 30; ++i) {
      for (int j = 0; j < 24; ++j) p.add(i, j);
    }
    PeriodicDelaunay dt;
    const PeriodicTriangulation& tri = dt.triangulate(p.x, p.y, box);
    ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(tri, p, box));
    if (offset == 0.0 || offset == 7.0) {
      for (std::size_t t = 0; t < tri.size(); ++t) {
        const auto& v = tri.triangles[t];
        const PairSeparation ab = separation(box, p.x[v[0]], p.y[v[0]], p.x[v[1]], p.y[v[1]]);
        const PairSeparation ac = separation(box, p.x[v[0]], p.y[v[0]], p.x[v[2]], p.y[v[2]]);
        EXPECT_EQ(ab.dx * ac.dy - ab.dy * ac.dx, 1.0);  // half unit squares
      }
    }
  }
}

TEST(Delaunay, PeriodicNonDyadicLatticeAndShift) {
  // Spacing 0.1 and offset 0.37 L: nothing is exactly representable, ties are near-ties.
  const LeesEdwardsBox box{3.0, 2.4, 0.37 * 3.0, 0.0};
  Points p;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 24; ++j) p.add(0.1 * i, 0.1 * j);
  }
  PeriodicDelaunay dt;
  ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(dt.triangulate(p.x, p.y, box), p, box));
}

TEST(Delaunay, PeriodicNearCocircularTrapezoidsAcrossTheShearedEdge) {
  // Columns x = fl(i + 0.1), rows y = j, offset a half-integer: a quad of two grains below the top
  // edge and two ghosts above it is an isosceles trapezoid up to the rounding of x, so its
  // Delaunay diagonal is decided by the last bits, and the ghosts' x + offset round again.
  for (const double offset : {15.5, 7.5, 0.5, 22.5}) {
    SCOPED_TRACE(offset);
    const LeesEdwardsBox box{30.0, 24.0, offset, 0.0};
    Points p;
    for (int i = 0; i < 30; ++i) {
      for (int j = 0; j < 24; ++j) p.add(i + 0.1, j);
    }
    PeriodicDelaunay dt;
    ASSERT_NO_FATAL_FAILURE(expect_torus_triangulation(dt.triangulate(p.x, p.y, box), p, box));
  }
}

TEST(Delaunay, PeriodicFewGrainsGrowTheMargin) {
  for (const std::size_t n : {1, 2, 3, 5, 12}) {
    SCOPED_TRACE(n);
    const LeesEdwardsBox box{10.0, 7.0, 3.7, 0.0};
    const Points p = uniform_points(n, box.length, box.height, static_cast<unsigned>(9 + n));
    PeriodicDelaunay dt;
    const PeriodicTriangulation& tri = dt.triangulate(p.x, p.y, box);
    ASSERT_EQ(tri.size(), 2 * n);
    EXPECT_NEAR(extended_area(dt), box.length * box.height, 1e-9 * box.length * box.height);
    for (std::size_t t = 0; t < tri.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const std::int32_t u = tri.neighbors[t][k];
        int back = 0;
        for (int m = 0; m < 3; ++m) back += tri.neighbors[u][m] == static_cast<std::int32_t>(t);
        EXPECT_GE(back, 1);
      }
    }
  }
  // Grains crowded into a third of the cell leave circumcircles far wider than the mean spacing:
  // the first margin is too thin and must grow.
  const LeesEdwardsBox box{10.0, 7.0, 3.7, 0.0};
  Points p = uniform_points(100, 0.3 * box.length, box.height, 20);
  PeriodicDelaunay dt;
  const PeriodicTriangulation& tri = dt.triangulate(p.x, p.y, box);
  EXPECT_GT(dt.attempts(), 1);
  EXPECT_GT(dt.margin(), 3.0);
  ASSERT_EQ(tri.size(), 2 * p.size());
  EXPECT_NEAR(extended_area(dt), box.length * box.height, 1e-9 * box.length * box.height);
}

TEST(Delaunay, PeriodicReusedFrameAllocatesNothingAndMatchesAFreshObject) {
  LeesEdwardsBox box;
  const Points first = jittered_lattice(60, 50, 1.0, 0.2, 10, box);
  box.offset = 0.37 * box.length;
  const LeesEdwardsBox second_box{box.length, box.height, 0.41 * box.length, 0.0};
  const Points second = jittered_lattice(60, 50, 1.0, 0.2, 11, box);
  PeriodicDelaunay reused;
  reused.triangulate(first.x, first.y, box);
  reused.triangulate(second.x, second.y, second_box);  // warms the exact-stage workspace too
  reused.triangulate(first.x, first.y, box);
  const long before = g_allocations.load();
  const PeriodicTriangulation& again = reused.triangulate(second.x, second.y, second_box);
  EXPECT_EQ(g_allocations.load() - before, 0);
  PeriodicDelaunay fresh;
  const PeriodicTriangulation& reference = fresh.triangulate(second.x, second.y, second_box);
  // The two objects start from different margins, so the order may differ but not the content.
  EXPECT_EQ(canonical(again), canonical(reference));
}

TEST(Delaunay, PeriodicRejectsBadInput) {
  const LeesEdwardsBox box{10.0, 10.0, 3.0, 0.0};
  PeriodicDelaunay dt;
  const std::vector<double> outside_x = {1.0, 11.0, 5.0}, outside_y = {1.0, 2.0, 3.0};
  EXPECT_THROW(dt.triangulate(outside_x, outside_y, box), std::invalid_argument);
  // (0, 10) is the image of (7, 0) one cell up: x - offset.
  const std::vector<double> twin_x = {7.0, 0.0, 5.0, 2.0}, twin_y = {0.0, 10.0, 5.0, 7.0};
  EXPECT_THROW(dt.triangulate(twin_x, twin_y, box), std::invalid_argument);
}

}  // namespace
}  // namespace shearcell
