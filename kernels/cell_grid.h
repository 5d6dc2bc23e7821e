#pragma once
// A grid of cells over the Lees–Edwards cell, each at least one list radius wide, and the stencil
// of cells a grain's neighbours can be in. Across the y boundary the image rows are shifted by the
// offset, so the wrapped rows of the stencil span four columns instead of three.
#include <algorithm>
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

/// Cells [first, last] of one grid row (row-major numbering, so their grains are contiguous in a
/// row-major binning) and the shift that carries a grain stored there to the image the stencil
/// means: its position seen from the stencil's centre cell is (x + shift_x, y + shift_y).
struct StencilRange {
  std::int32_t first, last;
  double shift_x, shift_y;
};

/// Calls visit(range) for runs of cells that together hold every grain within one cell side of a
/// grain in cell (column, row), each cell once: per stencil row one run, or two where the columns
/// wrap around x. The row above the top is the image above (y + H, x + offset), the row below the
/// bottom the image below.
template <class Visit>
inline void for_each_stencil_range(const CellGrid& g, const LeesEdwardsBox& box,
                                   std::int32_t column, std::int32_t row, Visit&& visit) {
  auto floor_div = [](std::int32_t a, std::int32_t b) {
    return a >= 0 ? a / b : -((-a + b - 1) / b);
  };
  for (int drow = -1; drow <= 1; ++drow) {
    std::int32_t r = row + drow;
    std::int32_t first_column = column - 1, columns = 3;
    double shift_x = 0, shift_y = 0;
    if (r < 0 || r >= g.ny) {
      // A grain at x in the wrapped row has its image at x + shift_x; the image columns that
      // overlap columns (column - 1 .. column + 1) are four, since the shift is not a whole cell.
      shift_x = r >= g.ny ? box.offset : -box.offset;
      shift_y = r >= g.ny ? box.height : -box.height;
      r = r >= g.ny ? 0 : g.ny - 1;
      const double lo = (column - 1) * g.width - shift_x;
      first_column = static_cast<std::int32_t>(std::floor(lo / g.width));
      columns = 4;
    }
    // Split the columns [first_column, first_column + columns) where they wrap around x.
    std::int32_t c = first_column;
    const std::int32_t end = first_column + columns;
    while (c < end) {
      const std::int32_t wraps = floor_div(c, g.nx);
      const std::int32_t run_end = std::min(end, (wraps + 1) * g.nx);
      const std::int32_t base = r * g.nx - wraps * g.nx;
      visit(StencilRange{base + c, base + run_end - 1, shift_x + wraps * box.length, shift_y});
      c = run_end;
    }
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
