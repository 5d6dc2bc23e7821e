#include "src/analysis/delaunay_spatial_sort.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#include "kernels/cell_grid.h"
#include "src/analysis/delaunay_core.h"

namespace shearcell::delaunay_detail {
namespace {

constexpr int kRounds = 6;  // the first round then holds 1/64 of the points

}  // namespace

void HilbertGridSort::build_curve(int log2_x, int log2_y) {
  log2_x_ = log2_x;
  log2_y_ = log2_y;
  const std::uint32_t cells_x = 1u << log2_x, cells_y = 1u << log2_y;
  // A 2^a x 2^b grid is a row (or column) of squares, each holding one curve (the cell grid's,
  // kernels/cell_grid.h, from (0, 0) to (side - 1, 0)); every square's curve ends next to where
  // the next one starts, so their concatenation is continuous.
  const bool along_x = log2_x >= log2_y;
  const std::uint32_t side = along_x ? cells_y : cells_x;
  curve_position_.resize(static_cast<std::size_t>(cells_x) * cells_y);
  for (std::uint32_t cy = 0; cy < cells_y; ++cy) {
    for (std::uint32_t cx = 0; cx < cells_x; ++cx) {
      // Across a row of squares the curve's x runs along the row; down a column the axes swap.
      const std::uint32_t along = along_x ? cx : cy, across = along_x ? cy : cx;
      const std::uint32_t square = along / side;
      curve_position_[static_cast<std::size_t>(cy) * cells_x + cx] =
          square * side * side +
          static_cast<std::uint32_t>(hilbert_index(along - square * side, across, side));
    }
  }
}

void HilbertGridSort::sort(std::span<const Point2> points, Point2 lower, Point2 upper,
                           Buffer<std::int32_t>& order) {
  const std::size_t n = points.size();
  const double width = std::max(upper.x - lower.x, 0.0);
  const double height = std::max(upper.y - lower.y, 0.0);
  // About two points per cell, cells about square: 2^(a + b) ~ n / 2 and 2^(a - b) ~ width /
  // height.
  const double log2_cells = std::log2(std::max(1.0, static_cast<double>(n) / 2.0));
  const double log2_aspect =
      (width > 0.0 && height > 0.0) ? std::clamp(std::log2(width / height), -16.0, 16.0) : 0.0;
  const int log2_x =
      std::clamp(static_cast<int>(std::lround(0.5 * (log2_cells + log2_aspect))), 0, 12);
  const int log2_y =
      std::clamp(static_cast<int>(std::lround(0.5 * (log2_cells - log2_aspect))), 0, 12);
  if (log2_x != log2_x_ || log2_y != log2_y_) build_curve(log2_x, log2_y);

  const std::uint32_t cells_x = 1u << log2_x, cells_y = 1u << log2_y;
  const double scale_x = width > 0.0 ? cells_x / width : 0.0;
  const double scale_y = height > 0.0 ? cells_y / height : 0.0;
  reserve_with_headroom(point_position_, n);
  point_position_.resize(n);
  reserve_with_headroom(point_cell_, n);
  point_cell_.resize(n);
  // Biased randomized insertion order (Amenta, Choi, Rote 2003): rounds of doubling size, each in
  // curve order. Early rounds span the whole set coarsely, so later points refine small triangles
  // instead of growing a frontier of long ones. A point's round comes from a hash of its index.
  const std::size_t cells = curve_position_.size();
  const int rounds = kRounds;
  reserve_with_headroom(bucket_start_, cells * rounds + 1);
  bucket_start_.assign(cells * rounds + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    // Clamped in floating point first, so NaN or far-out points cannot overflow the conversion.
    const double fx = std::clamp((points[i].x - lower.x) * scale_x, 0.0, cells_x - 1.0);
    const double fy = std::clamp((points[i].y - lower.y) * scale_y, 0.0, cells_y - 1.0);
    const auto cx = static_cast<std::uint32_t>(fx), cy = static_cast<std::uint32_t>(fy);
    std::uint32_t hash = static_cast<std::uint32_t>(i) * 0x9e3779b1u;
    hash ^= hash >> 15;
    hash *= 0x85ebca77u;
    hash ^= hash >> 13;
    const int round = rounds - 1 - std::min(std::countr_zero(hash | (1u << 31)), rounds - 1);
    const std::uint32_t cell = cy * cells_x + cx;
    point_cell_[i] = cell;
    const std::uint32_t position =
        static_cast<std::uint32_t>(round * cells) + curve_position_[cell];
    point_position_[i] = position;
    ++bucket_start_[position + 1];
  }
  for (std::size_t b = 1; b < bucket_start_.size(); ++b) bucket_start_[b] += bucket_start_[b - 1];
  reserve_with_headroom(order, n);
  order.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    order[bucket_start_[point_position_[i]]++] = static_cast<std::int32_t>(i);
  }
}

}  // namespace shearcell::delaunay_detail
