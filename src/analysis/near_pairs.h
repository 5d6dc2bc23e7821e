#pragma once
// The pairs of grains closer than a range, from a cell list of the Lees–Edwards cell: cells of at
// least the range on each side, each grain's 3 x 3 neighbourhood, the rows across the y boundary
// shifted by the offset. Hands each unordered pair (i < j) of neighbouring cells over once, so
// every pair closer than the range is among them; the caller keeps those it wants by distance.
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
  /// three cells, where a neighbourhood would meet itself.
  bool build(std::span<const double> x, std::span<const double> y, const LeesEdwardsBox& box,
             double range) {
    if (!(range > 0.0)) return false;
    const double columns = std::floor(box.length / range), rows = std::floor(box.height / range);
    if (!(columns >= 3.0 && rows >= 3.0) || columns * rows > 1e8) return false;
    columns_ = static_cast<std::int64_t>(columns);
    rows_ = static_cast<std::int64_t>(rows);
    width_ = box.length / columns;
    height_ = box.height / rows;
    range_ = range;
    const std::size_t n = x.size();
    cell_of_.resize(n);
    start_.assign(static_cast<std::size_t>(columns_ * rows_) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of_[i] = row_of(y[i]) * columns_ + column_of(x[i]);
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    grains_.resize(n);
    cursor_.assign(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      grains_[cursor_[cell_of_[i]]++] = static_cast<std::int32_t>(i);
    return true;
  }

  /// visit(x_i, y_i, xj, yj, count): grain i with `count` (at most kBatch) grains j > i of its
  /// neighbourhood, their positions gathered contiguously; every such j is handed over once.
  static constexpr std::size_t kBatch = 256;
  template <class Visit>
  void count(std::span<const double> x, std::span<const double> y, const LeesEdwardsBox& box,
             Visit&& visit) {
    const std::size_t n = x.size();
    batch_x_.resize(kBatch);
    batch_y_.resize(kBatch);
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t held = 0;
      const std::int64_t row = cell_of_[i] / columns_;
      for (std::int64_t dr = -1; dr <= 1; ++dr) {
        std::int64_t r = row + dr;
        double centre = x[i];
        // A row across the boundary is seen through the image the separation will choose.
        if (r < 0) {
          r += rows_;
          centre += box.offset;
        } else if (r >= rows_) {
          r -= rows_;
          centre -= box.offset;
        }
        const auto first = static_cast<std::int64_t>(std::floor((centre - range_) / width_));
        const auto last = static_cast<std::int64_t>(std::floor((centre + range_) / width_));
        for (std::int64_t c = first; c <= last; ++c) {
          const std::int64_t column = ((c % columns_) + columns_) % columns_;
          const std::int64_t cell = r * columns_ + column;
          for (std::int64_t k = start_[cell]; k < start_[cell + 1]; ++k) {
            const auto j = static_cast<std::size_t>(grains_[k]);
            if (j <= i) continue;
            batch_x_[held] = x[j];
            batch_y_[held] = y[j];
            if (++held == kBatch) {
              visit(x[i], y[i], batch_x_.data(), batch_y_.data(), held);
              held = 0;
            }
          }
        }
      }
      if (held > 0) visit(x[i], y[i], batch_x_.data(), batch_y_.data(), held);
    }
  }

 private:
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
  std::vector<std::int64_t> cell_of_, start_, cursor_;
  std::vector<std::int32_t> grains_;
  std::vector<double> batch_x_, batch_y_;
};

}  // namespace shearcell
