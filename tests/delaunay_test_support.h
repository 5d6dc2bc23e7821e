#pragma once
// Shared by the Delaunay tests: a point set, a jittered triangular lattice standing for a dense
// packing, and the invariants every periodic Lees–Edwards triangulation must satisfy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "kernels/lees_edwards.h"
#include "kernels/predicates.h"
#include "src/analysis/periodic_triangulation.h"

namespace shearcell::test_support {

struct Points {
  std::vector<double> x, y;
  void add(double px, double py) {
    x.push_back(px);
    y.push_back(py);
  }
  std::size_t size() const { return x.size(); }
  Point2 operator[](std::size_t i) const { return {x[i], y[i]}; }
};

// n points uniform in [0, width) x [0, height).
inline Points uniform_points(std::size_t n, double width, double height, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, width), uy(0.0, height);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.add(ux(rng), uy(rng));
  return p;
}

// A jittered triangular lattice of columns x rows sites; sets the box's sides.
inline Points jittered_lattice(int columns, int rows, double spacing, double jitter, unsigned seed,
                               LeesEdwardsBox& box) {
  box.length = columns * spacing;
  box.height = rows * spacing * std::sqrt(3.0) / 2.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> shake(-jitter, jitter);
  Points p;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      double x = (c + 0.5 * (r % 2)) * spacing + shake(rng);
      double y = (r + 0.5) * spacing * std::sqrt(3.0) / 2.0 + shake(rng);
      double vx = 0.0;
      wrap_into_cell(box, x, y, vx);
      p.add(x, y);
    }
  }
  return p;
}

// The torus invariants, with geometry through the Lees–Edwards separation.
inline void expect_torus_triangulation(const PeriodicTriangulation& tri, const Points& p,
                                       const LeesEdwardsBox& box) {
  const std::size_t n = p.size();
  ASSERT_EQ(tri.size(), 2 * n);
  ASSERT_EQ(tri.neighbors.size(), 2 * n);
  std::map<std::pair<std::int32_t, std::int32_t>, int> directed;
  std::vector<char> used(n, 0);
  double area = 0.0;
  for (std::size_t t = 0; t < tri.size(); ++t) {
    const auto& v = tri.triangles[t];
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(v[k], 0);
      ASSERT_LT(v[k], static_cast<std::int32_t>(n));
      used[v[k]] = 1;
      ++directed[{v[(k + 1) % 3], v[(k + 2) % 3]}];
      const std::int32_t u = tri.neighbors[t][k];
      ASSERT_GE(u, 0);
      ASSERT_LT(u, static_cast<std::int32_t>(tri.size()));
      int back = -1;
      for (int m = 0; m < 3; ++m) {
        if (tri.neighbors[u][m] == static_cast<std::int32_t>(t)) back = m;
      }
      ASSERT_GE(back, 0) << "neighbour relation not symmetric";
      EXPECT_EQ(tri.triangles[u][(back + 1) % 3], v[(k + 2) % 3]);
      EXPECT_EQ(tri.triangles[u][(back + 2) % 3], v[(k + 1) % 3]);
    }
    const PairSeparation ab = separation(box, p.x[v[0]], p.y[v[0]], p.x[v[1]], p.y[v[1]]);
    const PairSeparation ac = separation(box, p.x[v[0]], p.y[v[0]], p.x[v[2]], p.y[v[2]]);
    const double twice_area = ab.dx * ac.dy - ab.dy * ac.dx;
    ASSERT_GT(twice_area, 0.0) << "triangle " << t << " not counter-clockwise";
    area += 0.5 * twice_area;
    // No grain (nearest image) strictly inside the circumcircle, up to rounding of the images.
    const Point2 a{0.0, 0.0}, b{ab.dx, ab.dy}, c{ac.dx, ac.dy};
    const double scale = std::pow(ab.dx * ab.dx + ab.dy * ab.dy + ac.dx * ac.dx + ac.dy * ac.dy, 2);
    for (std::size_t q = 0; q < n; ++q) {
      const PairSeparation aq = separation(box, p.x[v[0]], p.y[v[0]], p.x[q], p.y[q]);
      if (std::abs(aq.dx) > 10.0 * std::sqrt(scale) || std::abs(aq.dy) > 10.0 * std::sqrt(scale)) {
        continue;
      }
      ASSERT_LE(predicates::incircle(a, b, c, {aq.dx, aq.dy}), 1e-9 * scale)
          << "grain " << q << " inside the circumcircle of triangle " << t;
    }
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), static_cast<long>(n));
  // Each directed edge once, its reverse once: 3N undirected edges, each in two triangles.
  EXPECT_EQ(directed.size(), 6 * n);
  std::size_t undirected = 0;
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(directed.count({edge.second, edge.first}), 1u);
    undirected += edge.first < edge.second;
  }
  EXPECT_EQ(undirected, 3 * n);
  EXPECT_NEAR(area, box.length * box.height, 1e-9 * box.length * box.height);
}

}  // namespace shearcell::test_support
