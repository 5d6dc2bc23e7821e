#pragma once
// The pairs of grains closer than a range, from a cell list of the Lees–Edwards cell: rows and
// columns of cells at least half the range on each side, the grains' positions copied in cell
// order so that the cells of one row are one contiguous run. Each grain is paired with the later
// grains of its own row and with every grain of the two rows above it within the range (seen
// through the offset across the y boundary), over the columns that x +/- the circle's half-width
// at that row's nearest edge touches: a half shell, so every pair is handed over once, and the
// candidates are copied as contiguous runs, with no per-candidate test.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "kernels/lees_edwards.h"

namespace shearcell {

class NearPairCells {
 public:
  /// Sorts the grains (positions in the cell) into cells; false when either side holds fewer than
  /// five half-range cells, where the rows above would meet the rows below, or a run of columns
  /// meet itself.
  bool build(std::span<const double> x, std::span<const double> y, const LeesEdwardsBox& box,
             double range) {
    if (!(range > 0.0)) return false;
    const double side = range / static_cast<double>(kRowsAbove);
    const double columns = std::floor(box.length / side), rows = std::floor(box.height / side);
    constexpr auto kLeast = static_cast<double>(2 * kRowsAbove + 1);
    if (!(columns >= kLeast && rows >= kLeast) || columns * rows > 1e8) return false;
    columns_ = static_cast<std::int64_t>(columns);
    rows_ = static_cast<std::int64_t>(rows);
    width_ = box.length / static_cast<double>(columns_);
    height_ = box.height / static_cast<double>(rows_);
    range_ = range;
    const std::size_t n = x.size();
    cell_of_.resize(n);
    start_.assign(static_cast<std::size_t>(columns_ * rows_) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of_[i] = row_of(y[i]) * columns_ + column_of(x[i]);
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    sorted_x_.resize(n);
    sorted_y_.resize(n);
    sorted_cell_.resize(n);
    cursor_.assign(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t slot = cursor_[cell_of_[i]]++;
      sorted_x_[slot] = x[i];
      sorted_y_[slot] = y[i];
      sorted_cell_[slot] = cell_of_[i];
    }
    return true;
  }

  std::size_t size() const { return sorted_x_.size(); }

  /// visit(x_i, y_i, xj, yj, count): a grain with `count` (at most kBatch) candidate partners at
  /// xj[0 .. count), yj[0 .. count), copied together from the runs of its cells. Over the grains of
  /// cell order [begin, end); over [0, size()) every pair closer than the range is handed over
  /// exactly once, and no pair twice.
  static constexpr std::size_t kBatch = 256;
  template <class Visit>
  void count(std::size_t begin, std::size_t end, const LeesEdwardsBox& box, Visit&& visit) const {
    const double* xs = sorted_x_.data();
    const double* ys = sorted_y_.data();
    // The runs are short (a few cells of a few grains); one batch per grain keeps the visitor's
    // vector loop long. Copying contiguous runs costs far less than the per-candidate test did.
    alignas(64) double batch_x[kBatch];
    alignas(64) double batch_y[kBatch];
    std::size_t held = 0;
    auto hand_over = [&](std::size_t p, std::int64_t first, std::int64_t last) {
      while (first < last) {
        const auto take = static_cast<std::size_t>(
            std::min<std::int64_t>(static_cast<std::int64_t>(kBatch - held), last - first));
        std::copy_n(xs + first, take, batch_x + held);
        std::copy_n(ys + first, take, batch_y + held);
        held += take;
        first += static_cast<std::int64_t>(take);
        if (held == kBatch) {
          visit(xs[p], ys[p], batch_x, batch_y, held);
          held = 0;
        }
      }
    };
    // A hair wider than the circle, so that rounding in the half-width never drops a pair at the
    // range; extra candidates fall outside it in the caller's distance test.
    const double widening = 1e-9 * range_;
    for (std::size_t p = begin; p < std::min(end, size()); ++p) {
      const std::int64_t row = sorted_cell_[p] / columns_;
      // Own row: the later grains (cell order) of the touched columns.
      const std::int64_t later = static_cast<std::int64_t>(p) + 1;
      for_each_run(row, xs[p], range_, [&](std::int64_t first, std::int64_t last) {
        hand_over(p, std::max(first, later), last);
      });
      // Rows above: a partner there is at least its bottom edge minus y away. Across the top they
      // are rows 0, 1, ..., whose image is shifted by +offset, so a grain at x there is near
      // x - offset of the row below.
      for (std::int64_t up = 1; up <= kRowsAbove; ++up) {
        const double gap = std::max(0.0, static_cast<double>(row + up) * height_ - ys[p]);
        if (!(gap < range_)) break;
        const double half_width = std::sqrt(range_ * range_ - gap * gap) + widening;
        std::int64_t above = row + up;
        double centre = xs[p];
        if (above >= rows_) {
          above -= rows_;
          centre -= box.offset;
        }
        for_each_run(above, centre, half_width,
                     [&](std::int64_t first, std::int64_t last) { hand_over(p, first, last); });
      }
      if (held > 0) visit(xs[p], ys[p], batch_x, batch_y, held);
      held = 0;
    }
  }

 private:
  /// Cells of range / kRowsAbove: a grain's partners lie in its own row and the kRowsAbove rows
  /// above it (or below), in at most 2 kRowsAbove + 1 columns.
  static constexpr std::int64_t kRowsAbove = 2;
  /// The grains (cell order) of the columns of `row` that [centre - half_width, centre +
  /// half_width] touches, as one or two contiguous runs [first, last) (two when the columns wrap).
  template <class Run>
  void for_each_run(std::int64_t row, double centre, double half_width, Run&& run) const {
    const auto first = static_cast<std::int64_t>(std::floor((centre - half_width) / width_));
    const auto last = static_cast<std::int64_t>(std::floor((centre + half_width) / width_));
    // At most 2 kRowsAbove + 1 columns (width >= range / kRowsAbove, at least that many of them):
    // none twice.
    const std::int64_t wrapped_first = ((first % columns_) + columns_) % columns_;
    const std::int64_t span = std::min<std::int64_t>(last - first + 1, columns_);
    const std::int64_t row_start = row * columns_;
    if (wrapped_first + span <= columns_) {
      run(start_[row_start + wrapped_first], start_[row_start + wrapped_first + span]);
    } else {
      run(start_[row_start + wrapped_first], start_[row_start + columns_]);
      run(start_[row_start], start_[row_start + wrapped_first + span - columns_]);
    }
  }
  std::int64_t column_of(double x) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(x / width_)), 0,
                                    columns_ - 1);
  }
  std::int64_t row_of(double y) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(y / height_)), 0,
                                    rows_ - 1);
  }
  std::int64_t columns_ = 0, rows_ = 0;
  double width_ = 1, height_ = 1, range_ = 1;
  std::vector<std::int64_t> cell_of_, start_, cursor_, sorted_cell_;
  std::vector<double> sorted_x_, sorted_y_;
};

}  // namespace shearcell
