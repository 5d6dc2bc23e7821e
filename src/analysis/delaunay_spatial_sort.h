#pragma once
// Spatially coherent insertion order for the Delaunay triangulation: a counting sort of the points
// into a grid of cells numbered along a Hilbert curve. Consecutive points are then close, so the
// walk from the last new triangle is short and the triangles it touches are still in cache.
// Internal to src/analysis.
#include <cstdint>
#include <span>
#include <vector>

#include "kernels/predicates.h"
#include "src/analysis/delaunay_core.h"

namespace shearcell::delaunay_detail {

class HilbertGridSort {
 public:
  /// Fills `order` with the indices of `points`, sorted by cell along the curve (input order within
  /// a cell). Points outside [lower, upper] are clamped into the border cells. The grid has about
  /// two points per cell; the curve of a given grid shape is computed once and kept.
  void sort(std::span<const Point2> points, Point2 lower, Point2 upper,
            Buffer<std::int32_t>& order);
  /// The grid cell (row-major) of input point i in the last sort, and the number of cells.
  std::uint32_t cell_of(std::size_t i) const { return point_cell_[i]; }
  std::size_t cell_count() const { return curve_position_.size(); }

 private:
  void build_curve(int log2_x, int log2_y);

  int log2_x_ = -1, log2_y_ = -1;
  std::vector<std::uint32_t> curve_position_;  // per cell (row-major): position along the curve
  Buffer<std::uint32_t> point_position_;       // per point: its round and cell's curve position
  Buffer<std::uint32_t> point_cell_;           // per point: its cell
  std::vector<std::uint32_t> bucket_start_;    // per curve position: first slot in `order`
};

}  // namespace shearcell::delaunay_detail
