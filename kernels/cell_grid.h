#pragma once
// A grid of cells over the Lees–Edwards cell, each at least one list radius wide, and the stencil
// of cells a grain's neighbours can be in. Across the y boundary the image rows are shifted by the
// offset, so the wrapped rows of the stencil span four columns instead of three.
#include <cmath>
#include <cstdint>

#include "kernels/lees_edwards.h"

namespace shearcell {

struct CellGrid {
  std::int32_t nx = 0, ny = 0;
  double width = 0, height = 0;  ///< cell sides, >= the list radius

  static CellGrid over(const LeesEdwardsBox& box, double list_radius) {
    CellGrid g;
    g.nx = static_cast<std::int32_t>(std::floor(box.length / list_radius));
    g.ny = static_cast<std::int32_t>(std::floor(box.height / list_radius));
    g.width = box.length / g.nx;
    g.height = box.height / g.ny;
    return g;
  }
  /// The stencil visits every neighbour cell once only when the wrapped rows' four columns and the
  /// three rows are distinct.
  bool valid() const { return nx >= 4 && ny >= 3; }
  std::int32_t column(double x) const {
    const auto c = static_cast<std::int32_t>(x / width);
    return c < nx ? c : nx - 1;
  }
  std::int32_t row(double y) const {
    const auto r = static_cast<std::int32_t>(y / height);
    return r < ny ? r : ny - 1;
  }
  std::int32_t count() const { return nx * ny; }
};

/// Calls visit(cell) for every cell that may hold a grain within one cell side of a grain in cell
/// (column, row), each once.
template <class Visit>
inline void for_each_stencil_cell(const CellGrid& g, const LeesEdwardsBox& box, std::int32_t column,
                                  std::int32_t row, Visit&& visit) {
  auto wrap_column = [&](std::int32_t c) { return ((c % g.nx) + g.nx) % g.nx; };
  for (int drow = -1; drow <= 1; ++drow) {
    std::int32_t r = row + drow;
    if (r >= 0 && r < g.ny) {
      for (int dc = -1; dc <= 1; ++dc) visit(r * g.nx + wrap_column(column + dc));
      continue;
    }
    // The row above the top is the image above, shifted by +offset: a grain at x there sits at
    // x - offset in row 0. The row below the bottom is the mirror.
    const double shift = r >= g.ny ? -box.offset : box.offset;
    r = r >= g.ny ? 0 : g.ny - 1;
    const double lo = (column - 1) * g.width + shift;
    const auto first = static_cast<std::int32_t>(std::floor(lo / g.width));
    for (int dc = 0; dc < 4; ++dc) visit(r * g.nx + wrap_column(first + dc));
  }
}

/// Position of cell (column, row) along a Hilbert curve over an order x order square (order a power
/// of two covering the grid): sorting grains by it keeps neighbours close in memory.
inline std::uint64_t hilbert_index(std::uint32_t column, std::uint32_t row, std::uint32_t order) {
  std::uint64_t index = 0;
  std::uint32_t x = column, y = row;
  for (std::uint32_t s = order / 2; s > 0; s /= 2) {
    const std::uint32_t rx = (x & s) ? 1 : 0;
    const std::uint32_t ry = (y & s) ? 1 : 0;
    index += static_cast<std::uint64_t>(s) * s * ((3 * rx) ^ ry);
    if (ry == 0) {
      if (rx == 1) {
        x = order - 1 - x;
        y = order - 1 - y;
      }
      const std::uint32_t t = x;
      x = y;
      y = t;
    }
  }
  return index;
}

}  // namespace shearcell
