#pragma once
// Repair of a periodic Lees–Edwards Delaunay triangulation from one frame to the next by edge
// flips (Lawson), for frames close enough that the grains' stars change by a few flips. Internal to
// src/analysis; `PeriodicDelaunay::update` drives it.
//
// Representation: the 2N triangles of the torus, each as three grains with a periodic image shift
// per corner: corner k stands for grain + i (L, 0) + j (offset, H). A triangle's shifts are kept
// normalized so that its corner of smallest (grain, j, i) key is the real grain, as the rebuild
// keeps its triangles. Across an edge the neighbour's frame differs from this one by the lattice
// translation that brings the shared vertices together, read from their shifts.
//
// Moving to the next frame:
// - The offset may wrap by a multiple k of L between frames ([0, L) in the engine): with the
//   continuous offset o = offset' + k L, the image (i, j) is (i + k j, j) at the new offset.
// - A grain that crossed an edge of the cell is brought back by the engine by a lattice vector
//   a (L, 0) + b (offset, H) (b from the jump in y, a from the jump in x left after b): every
//   corner of that grain takes shift (i - a, j - b), so each triangle keeps its shape.
// The shifts in y of the images across the sheared boundary never change with the offset: their
// x follows the offset, which is the motion of the image above.
//
// Validity: with the new positions every triangle must be counter-clockwise (exact orient2d) and
// their areas must sum to one cell (positive triangles glued edge to edge by consistent
// translations cover the torus a whole number of times, and a cover of the torus by itself with
// degree one has no branch point, so it is a triangulation). Otherwise the repair gives up and the
// caller rebuilds. On a valid triangulation of the flat torus Lawson's flips end at the Delaunay
// triangulation (Bobenko and Springborn, "A discrete Laplace–Beltrami operator for simplicial
// surfaces", 2007, for any flat surface). The in-circle test is exact and breaks cocircular ties
// by the same symbolic perturbation as the rebuild (delaunay_core.h: keys (grain, j, i), the
// lifted point of largest key moves most), so the two perturbed triangulations are the same
// unique one and the repaired edge set is the rebuild's exactly, lattices included. An illegal edge
// always has a strictly convex quadrilateral (a point inside the circle of a triangle and beyond
// one of its edges sees that edge's ends on opposite sides), so every flip is valid.
#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <vector>

#include "kernels/lees_edwards.h"
#include "kernels/predicates.h"
#include "src/analysis/periodic_triangulation.h"

namespace shearcell::delaunay_detail {

class FlipRepair {
 public:
  /// One corner of a rebuilt triangle: which image of which grain.
  struct Corner {
    std::int32_t grain;
    std::int32_t i;
    std::int32_t j;
  };

  /// Starts from a rebuilt frame: corners[t][k] the image at corner k of triangle t, neighbors as
  /// in `PeriodicTriangulation`, slots[t][k] the edge's slot in that neighbour when known (else
  /// -1: it is looked up), grains the frame's positions.
  void reset(std::span<const std::array<Corner, 3>> corners,
             const std::vector<std::array<std::int32_t, 3>>& neighbors,
             std::span<const std::array<std::int8_t, 3>> slots, std::span<const Point2> grains,
             const LeesEdwardsBox& box);
  /// Whether a frame has been taken (and no failed repair has spoiled it since).
  bool ready() const { return ready_; }
  void invalidate() { ready_ = false; }
  std::size_t grain_count() const { return previous_.size(); }

  /// Moves to the grains' new positions and restores the Delaunay property by flips, writing the
  /// result. False when the repair cannot be done (a triangle would invert or degenerate, a shift
  /// outgrows the range the exact arithmetic assumes, or the flips run away): the state is then
  /// spoiled and the caller rebuilds.
  bool repair(std::span<const Point2> grains, const LeesEdwardsBox& box,
              PeriodicTriangulation& result);

  /// Flips of the last repair.
  std::size_t flips() const { return flips_; }
  /// The image at corner k of triangle t of the last repaired (or reset) frame, at its offset.
  Corner corner(std::size_t t, int k) const {
    const Triangle& tri = triangles_[t];
    return {tri.grain[k], tri.i[k], tri.j[k]};
  }
  std::size_t size() const { return triangles_.size(); }

 private:
  struct Triangle {
    std::int32_t grain[3];
    std::int32_t across[3];  // 4 u + m: the edge is opposite vertex m of triangle u
    std::int8_t i[3];
    std::int8_t j[3];
  };
  struct Image {
    std::int32_t grain;
    int i, j;
  };
  /// A triangle's prepared in-circle test (apex: corner 2), as TriangulationCore's.
  struct Circle {
    Point2 apex;
    predicates::CircleCoefficients coefficients;
  };

  bool legal(std::int32_t t, int k) const;
  bool flip(std::int32_t t, int k);
  void normalize(Triangle& tri) const;
  /// Prepares the circle of triangle t; returns the largest coordinate difference of its corners.
  double prepare(std::int32_t t);
  void widen_bounds(double triangle_extent);
  /// Whether the filters' coordinate error bound covers these images.
  static bool filterable(std::initializer_list<Image> images);
  Point2 position(const Image& v) const;
  int orient(const Image& a, const Image& b, const Image& c) const;
  int incircle(const Image& a, const Image& b, const Image& c, const Image& d) const;
  int tie_break(const Image& a, const Image& b, const Image& c, const Image& d) const;

  std::vector<Triangle> triangles_;
  std::vector<Circle> circles_;
  // Static filters for every quadrilateral of two triangles: twice the largest coordinate
  // difference within a triangle bounds the differences within a pair of neighbours.
  double triangle_extent_ = 0.0;
  predicates::StaticBounds bounds_{};
  std::vector<Point2> previous_;  // the grains of the last frame
  std::vector<std::int8_t> wrap_a_, wrap_b_;
  std::vector<std::int32_t> pending_;  // edge handles still to check
  std::span<const Point2> grains_;     // the frame being repaired
  LeesEdwardsBox box_;
  double previous_offset_ = 0.0;
  double coordinate_error_ = 0.0;  // bound on |rounded - exact| of an image coordinate
  std::size_t flips_ = 0;
  bool ready_ = false;
};

}  // namespace shearcell::delaunay_detail
