#pragma once
// Delaunay triangulations of grain centres: `Delaunay2D` for a plain planar point set and
// `PeriodicDelaunay` for one frame of the Lees–Edwards cell. Both insert the points by
// Bowyer–Watson in a Hilbert order with exact predicates (kernels/predicates.h) and keep every
// buffer from call to call, so a frame after the first of a similar size allocates nothing.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "kernels/lees_edwards.h"
#include "kernels/predicates.h"
#include "src/analysis/delaunay_core.h"
#include "src/analysis/delaunay_repair.h"
#include "src/analysis/delaunay_spatial_sort.h"
#include "src/analysis/periodic_triangulation.h"

namespace shearcell {

/// Delaunay triangulation of points in the plane. Cocircular ties are broken by a symbolic
/// perturbation keyed on the input index, so degenerate sets (lattices, circles) still give one
/// valid Delaunay triangulation. Collinear-only or fewer than three distinct points give none.
class Delaunay2D {
 public:
  /// Triangulates the points (x[i], y[i]), which must be finite. A point equal to an earlier one
  /// is left out (see `duplicates`).
  void triangulate(std::span<const double> x, std::span<const double> y);

  /// The finite triangles: indices into the input, counter-clockwise.
  const std::vector<std::array<std::int32_t, 3>>& triangles() const { return triangles_; }
  /// neighbors()[t][k]: the triangle across the edge opposite vertex k, -1 across the hull.
  const std::vector<std::array<std::int32_t, 3>>& neighbors() const { return neighbors_; }
  /// Pairs (left-out point, the earlier point it equals), input indices.
  const std::vector<std::array<std::int32_t, 2>>& duplicates() const { return duplicates_; }

 private:
  template <class T>
  using Buffer = delaunay_detail::Buffer<T>;

  delaunay_detail::HilbertGridSort sorter_;
  delaunay_detail::TriangulationCore core_;
  Buffer<Point2> input_;
  Buffer<std::int32_t> order_;          // insertion position -> input index
  Buffer<std::int32_t> compact_index_;  // core triangle -> index in triangles_, or -1
  std::vector<std::array<std::int32_t, 3>> triangles_, neighbors_;
  std::vector<std::array<std::int32_t, 2>> duplicates_;
};

/// One point of the extended (real + ghost) set: grain + i (L, 0) + j (offset, H).
struct PeriodicImage {
  std::int32_t grain;
  std::int32_t i;
  std::int32_t j;
};

/// Delaunay triangulation of one frame of the Lees–Edwards cell.
///
/// The grains are copied to the ghost images that fall within a margin m of the cell, the real and
/// ghost points are triangulated together, and each periodic triangle is kept once: in the
/// translate where its vertex of smallest (grain, j, i) is the real grain. The result is checked
/// sound: every triangle with a real vertex must have its circumdisk inside the ghost region, which
/// makes it a Delaunay triangle of the infinite periodic set; otherwise m grows and the frame is
/// redone. Ghost coordinates that round (x + offset) do not make images inconsistent: predicates
/// are exact on the exact images.
class PeriodicDelaunay {
 public:
  /// Triangulates grains (x[g], y[g]), g < N, which must lie in [0, L] x [0, H] and be distinct.
  /// The result has 2N triangles with vertices 0..N-1.
  const PeriodicTriangulation& triangulate(std::span<const double> x, std::span<const double> y,
                                           const LeesEdwardsBox& box);

  /// The next frame of a sequence: repairs the last frame's triangulation by edge flips
  /// (delaunay_repair.h) when it can, else triangulates afresh. The result has the edge set of
  /// `triangulate` on the same frame, its triangles in another order. Returns whether it fell back
  /// to triangulating (a first frame, another number of grains, a triangle that would invert).
  /// The extended-set accessors below describe the last frame that was triangulated afresh.
  bool update(std::span<const double> x, std::span<const double> y, const LeesEdwardsBox& box);
  /// Edge flips of the last update (0 when it fell back).
  std::size_t flips() const { return repair_.flips(); }
  /// The image of corner k of result().triangles[t]: corner k is that grain + i (L, 0) +
  /// j (offset, H) of the frame's box, the corner of smallest (grain, j, i) being the real grain.
  PeriodicImage corner(std::size_t t, int k) const;

  const PeriodicTriangulation& result() const { return result_; }
  /// The ghost margin the last frame was triangulated with.
  double margin() const { return margin_used_; }
  /// Triangulations the last frame took (1 unless the margin had to grow).
  int attempts() const { return attempts_; }

  /// The triangulated point set of the last frame: the N grains first, then the ghosts.
  std::span<const Point2> extended_points() const { return extended_points_; }
  /// For each extended point, which image of which grain it is.
  std::span<const PeriodicImage> extended_images() const { return extended_images_; }
  /// The kept triangles as extended-point indices, in the order of `result().triangles`.
  std::span<const std::array<std::int32_t, 3>> extended_triangles() const {
    return extended_triangles_;
  }

 private:
  void load_grains(std::span<const double> x, std::span<const double> y, const LeesEdwardsBox& box);
  void triangulate_loaded(const LeesEdwardsBox& box);
  void build_extended_set(const LeesEdwardsBox& box, double margin);
  double classify(const LeesEdwardsBox& box);
  void extract();
  std::int32_t resolve_neighbor(std::int32_t t, int k) const;
  template <class Matches>
  std::int32_t find_around_grain(std::int32_t grain, const Matches& matches) const;

  template <class T>
  using Buffer = delaunay_detail::Buffer<T>;

  delaunay_detail::HilbertGridSort sorter_;
  delaunay_detail::TriangulationCore core_;
  Buffer<Point2> grains_;
  Buffer<Point2> extended_points_;
  Buffer<std::int64_t> extended_keys_;
  Buffer<PeriodicImage> extended_images_;
  Buffer<std::int32_t> order_;               // insertion position -> extended index
  Buffer<std::int32_t> vertex_of_grain_;     // grain -> insertion position of its real point
  Buffer<std::int32_t> triangle_of_vertex_;  // insertion position -> a finite triangle around it
  Buffer<std::int32_t> kept_index_;          // core triangle -> index in the result, or -1
  Buffer<std::int32_t> kept_;                // result index -> core triangle
  Buffer<std::int32_t> unresolved_;          // 3 q + k: edges whose neighbour is not kept
  Buffer<std::array<std::int32_t, 3>> extended_triangles_;
  PeriodicTriangulation result_;
  delaunay_detail::FlipRepair repair_;
  std::vector<std::array<delaunay_detail::FlipRepair::Corner, 3>> rebuilt_corners_;
  std::vector<std::array<std::int8_t, 3>> rebuilt_slots_;  // -1: the neighbour is a translate
  bool result_from_repair_ = false;  // whether corner() reads repair_ (else the extended set)
  double coordinate_error_ = 0.0;
  double next_margin_ = 0.0;
  double margin_used_ = 0.0;
  int attempts_ = 0;
};

}  // namespace shearcell
