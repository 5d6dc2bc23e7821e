// Our Delaunay triangulations against CGAL's Delaunay_triangulation_2 (exact predicates, inexact
// constructions): the same edge set on random and clustered planar sets, and on sheared periodic
// frames the kept triangles are exactly CGAL's triangles of the same real + ghost points that have
// their lowest (grain, j, i) vertex real, whether triangulated afresh or repaired by flips from the
// frame before (PeriodicDelaunay::update).
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/delaunay.h"
#include "tests/ulp_nudge.h"

namespace shearcell {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase>;
using CgalDelaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
using Edge = std::pair<int, int>;
using Triangle = std::array<int, 3>;

CgalDelaunay cgal_triangulation(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<std::pair<Kernel::Point_2, int>> points;
  for (std::size_t i = 0; i < x.size(); ++i) points.emplace_back(Kernel::Point_2(x[i], y[i]), i);
  CgalDelaunay dt;
  dt.insert(points.begin(), points.end());
  return dt;
}

std::set<Edge> cgal_edges(const CgalDelaunay& dt) {
  std::set<Edge> edges;
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    const int a = e->first->vertex(CgalDelaunay::cw(e->second))->info();
    const int b = e->first->vertex(CgalDelaunay::ccw(e->second))->info();
    edges.insert({std::min(a, b), std::max(a, b)});
  }
  return edges;
}

template <class Triangles>
std::set<Edge> edges_of(const Triangles& triangles) {
  std::set<Edge> edges;
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  return edges;
}

void expect_same_planar_edges(const std::vector<double>& x, const std::vector<double>& y) {
  Delaunay2D ours;
  ours.triangulate(x, y);
  const std::set<Edge> expected = cgal_edges(cgal_triangulation(x, y));
  const std::set<Edge> actual = edges_of(ours.triangles());
  EXPECT_EQ(actual.size(), expected.size());
  EXPECT_TRUE(actual == expected);
}

TEST(DelaunayAgainstCgal, RandomPlanarSet) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<double> x(20000), y(20000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = u(rng);
    y[i] = u(rng);
  }
  ASSERT_NO_FATAL_FAILURE(expect_same_planar_edges(x, y));
}

TEST(DelaunayAgainstCgal, ClusteredPlanarSet) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> centre(0.0, 1000.0);
  std::normal_distribution<double> spread(0.0, 1.0);
  std::vector<double> x, y;
  for (int cluster = 0; cluster < 20; ++cluster) {
    const double cx = centre(rng), cy = centre(rng);
    const double scale = cluster % 4 == 0 ? 1e-6 : (cluster % 4 == 1 ? 1e-2 : 3.0);
    for (int i = 0; i < 800; ++i) {
      x.push_back(cx + scale * spread(rng));
      y.push_back(cy + scale * spread(rng));
    }
  }
  ASSERT_NO_FATAL_FAILURE(expect_same_planar_edges(x, y));
}

// Points 1-4 ulps off concentric circles at a large offset: nearly every in-circle test is
// near-cocircular (the prepared filter abstains, the exact stage decides), none exactly so.
TEST(DelaunayAgainstCgal, PointsAFewUlpsOffCircles) {
  shearcell::test_support::UlpNudge nudge(23);
  for (const double offset : {1e6 + 0.25, -3.5e7}) {
    std::vector<double> x, y;
    for (int ring = 1; ring <= 20; ++ring) {
      for (int k = 0; k < 200; ++k) {
        const double t = 2.0 * M_PI * k / 200.0;
        x.push_back(nudge(offset + ring * std::cos(t)));
        y.push_back(nudge(offset + ring * std::sin(t)));
      }
    }
    ASSERT_NO_FATAL_FAILURE(expect_same_planar_edges(x, y)) << offset;
  }
}

// The lowest (grain, j, i) vertex of a triangle, as our kept rule orders them.
std::tuple<int, int, int> image_key(const PeriodicImage& image) {
  return {image.grain, image.j, image.i};
}

void expect_periodic_frame_matches_cgal(const std::vector<double>& x, const std::vector<double>& y,
                                        const LeesEdwardsBox& box) {
  PeriodicDelaunay ours;
  const PeriodicTriangulation& result = ours.triangulate(x, y, box);
  ASSERT_EQ(result.size(), 2 * x.size());
  std::vector<double> ex, ey;
  for (const Point2 p : ours.extended_points()) {
    ex.push_back(p.x);
    ey.push_back(p.y);
  }
  const std::span<const PeriodicImage> images = ours.extended_images();
  const CgalDelaunay dt = cgal_triangulation(ex, ey);

  // CGAL's triangles whose lowest vertex is a real grain: one per periodic triangle.
  std::set<Triangle> expected;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    Triangle t = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
    const int lowest = *std::min_element(t.begin(), t.end(), [&](int a, int b) {
      return image_key(images[a]) < image_key(images[b]);
    });
    if (images[lowest].i != 0 || images[lowest].j != 0) continue;
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    expected.insert(t);
  }
  std::set<Triangle> actual;
  for (const auto& v : ours.extended_triangles()) {
    Triangle t = {v[0], v[1], v[2]};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    actual.insert(t);
  }
  EXPECT_EQ(actual.size(), 2 * x.size());
  EXPECT_TRUE(actual == expected) << actual.size() << " kept, CGAL " << expected.size();

  // And every edge among the kept triangles is a CGAL edge.
  const std::set<Edge> cgal = cgal_edges(dt);
  std::size_t missing = 0;
  for (const Edge& e : edges_of(ours.extended_triangles())) missing += cgal.count(e) == 0;
  EXPECT_EQ(missing, 0u);
}

TEST(DelaunayAgainstCgal, ShearedPeriodicFrames) {
  for (const double offset_fraction : {0.0, 0.37, 0.73}) {
    SCOPED_TRACE(offset_fraction);
    const LeesEdwardsBox box{70.0, 50.0, offset_fraction * 70.0, 0.05};
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> ux(0.0, box.length), uy(0.0, box.height);
    std::vector<double> x(3000), y(3000);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = ux(rng);
      y[i] = uy(rng);
    }
    ASSERT_NO_FATAL_FAILURE(expect_periodic_frame_matches_cgal(x, y, box));
  }
}

TEST(DelaunayAgainstCgal, DenseShearedPacking) {
  // A jittered triangular lattice, 60 x 52 sites, sheared by 0.37 L.
  LeesEdwardsBox box{60.0, 52 * std::sqrt(3.0) / 2.0, 0.0, 0.0};
  box.offset = 0.37 * box.length;
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> shake(-0.2, 0.2);
  std::vector<double> x, y;
  for (int r = 0; r < 52; ++r) {
    for (int c = 0; c < 60; ++c) {
      double px = c + 0.5 * (r % 2) + shake(rng);
      double py = (r + 0.5) * std::sqrt(3.0) / 2.0 + shake(rng);
      double vx = 0.0;
      wrap_into_cell(box, px, py, vx);
      x.push_back(px);
      y.push_back(py);
    }
  }
  ASSERT_NO_FATAL_FAILURE(expect_periodic_frame_matches_cgal(x, y, box));
}

// A periodic triangle as the images at its corners, from the corner of smallest (grain, j, i),
// translated so that corner is real: (grain, i, j) three times.
using ImageTriangle = std::array<int, 9>;

ImageTriangle image_triangle(std::array<PeriodicImage, 3> c) {
  int first = 0;
  for (int k = 1; k < 3; ++k) {
    if (image_key(c[k]) < image_key(c[first])) first = k;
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

TEST(DelaunayAgainstCgal, RepairedShearedFrames) {
  // A jittered triangular lattice sheared frame after frame (0.01 strain, fluctuations of 0.01
  // spacing): each repaired frame has exactly the periodic triangles CGAL finds among the real +
  // ghost points of that frame.
  LeesEdwardsBox box{40.0, 36 * std::sqrt(3.0) / 2.0, 0.0, 0.0};
  box.offset = 0.93 * box.length;
  std::mt19937_64 rng(25);
  std::uniform_real_distribution<double> shake(-0.2, 0.2);
  std::normal_distribution<double> fluctuation(0.0, 0.01);
  std::vector<double> x, y;
  for (int r = 0; r < 36; ++r) {
    for (int c = 0; c < 40; ++c) {
      double px = c + 0.5 * (r % 2) + shake(rng);
      double py = (r + 0.5) * std::sqrt(3.0) / 2.0 + shake(rng);
      double vx = 0.0;
      wrap_into_cell(box, px, py, vx);
      x.push_back(px);
      y.push_back(py);
    }
  }
  PeriodicDelaunay repaired;
  repaired.update(x, y, box);
  int repairs = 0;
  for (int frame = 0; frame < 10; ++frame) {
    SCOPED_TRACE(frame);
    const double strain = 0.01;
    box.offset += strain * box.height;
    box.offset -= box.length * std::floor(box.offset / box.length);
    for (std::size_t g = 0; g < x.size(); ++g) {
      double px = x[g] + strain * (y[g] - 0.5 * box.height) + fluctuation(rng);
      double py = y[g] + fluctuation(rng);
      double vx = 0.0;
      wrap_into_cell(box, px, py, vx);
      x[g] = px;
      y[g] = py;
    }
    repairs += !repaired.update(x, y, box);

    PeriodicDelaunay fresh;
    fresh.triangulate(x, y, box);
    std::vector<double> ex, ey;
    for (const Point2 p : fresh.extended_points()) {
      ex.push_back(p.x);
      ey.push_back(p.y);
    }
    const std::span<const PeriodicImage> images = fresh.extended_images();
    const CgalDelaunay dt = cgal_triangulation(ex, ey);
    std::set<ImageTriangle> expected;
    for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
      const ImageTriangle t =
          image_triangle({images[f->vertex(0)->info()], images[f->vertex(1)->info()],
                          images[f->vertex(2)->info()]});
      int lowest = 0;
      for (int k = 1; k < 3; ++k) {
        if (image_key(images[f->vertex(k)->info()]) < image_key(images[f->vertex(lowest)->info()]))
          lowest = k;
      }
      const PeriodicImage& low = images[f->vertex(lowest)->info()];
      if (low.i == 0 && low.j == 0) expected.insert(t);
    }
    std::set<ImageTriangle> actual;
    for (std::size_t t = 0; t < repaired.result().size(); ++t) {
      actual.insert(
          image_triangle({repaired.corner(t, 0), repaired.corner(t, 1), repaired.corner(t, 2)}));
    }
    EXPECT_EQ(actual.size(), 2 * x.size());
    EXPECT_TRUE(actual == expected) << actual.size() << " repaired, CGAL " << expected.size();
  }
  EXPECT_EQ(repairs, 10);
}

}  // namespace
}  // namespace shearcell
