#pragma once
// Means and standard errors over the measured window from independent blocks: the window is cut
// into equal strain blocks, each block's mean is one sample, and the standard error is the spread
// of block means over sqrt(blocks). Blocks long compared with the correlation strain (about one
// strain in dense flow) make the block means nearly independent.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "src/core/block_error.h"

namespace shearcell {

/// Blocks of the measured window: one per unit of `run.measure_strain`, floor(measure_strain),
/// clamped to 5..25.
inline std::int64_t measure_block_count(double measure_strain) {
  return std::clamp<std::int64_t>(std::llround(std::floor(measure_strain)), 5, 25);
}

/// Blocks of a window laid out with length `layout_strain` and lengthened to `window_strain`:
/// the laid-out blocks' width is kept, so the window must be a whole number of them (to 1e-9 of a
/// block); nullopt when it is not.
inline std::optional<std::int64_t> extended_block_count(double layout_strain,
                                                        double window_strain) {
  const auto laid_out = measure_block_count(layout_strain);
  const double blocks = window_strain / layout_strain * static_cast<double>(laid_out);
  const double whole = std::round(blocks);
  if (!(std::fabs(blocks - whole) <= 1e-9 * std::max(1.0, whole)) || whole < 1) return std::nullopt;
  return static_cast<std::int64_t>(whole);
}

class BlockAccumulator {
 public:
  explicit BlockAccumulator(std::size_t blocks = 25) : sums_(blocks, 0.0), counts_(blocks, 0) {}
  void add(std::size_t block, double value) {
    if (block >= sums_.size()) block = sums_.size() - 1;
    sums_[block] += value;
    ++counts_[block];
  }
  std::size_t blocks() const { return sums_.size(); }
  bool has(std::size_t b) const { return counts_[b] > 0; }
  double block_mean(std::size_t b) const { return sums_[b] / static_cast<double>(counts_[b]); }
  double mean() const {
    double s = 0;
    std::int64_t c = 0;
    for (std::size_t b = 0; b < sums_.size(); ++b) {
      s += sums_[b];
      c += counts_[b];
    }
    return c > 0 ? s / static_cast<double>(c) : NAN;
  }
  /// Standard error of f(block means of a, block means of b...) for a ratio, via block values.
  template <class F>
  static std::pair<double, double> mean_and_error(const std::vector<const BlockAccumulator*>& parts,
                                                  F&& combine) {
    std::vector<double> values;
    const std::size_t nb = parts.front()->blocks();
    std::vector<double> means(parts.size());
    for (std::size_t b = 0; b < nb; ++b) {
      bool ok = true;
      for (std::size_t k = 0; k < parts.size(); ++k) {
        if (!parts[k]->has(b))
          ok = false;
        else
          means[k] = parts[k]->block_mean(b);
      }
      if (ok) values.push_back(combine(means));
    }
    for (std::size_t k = 0; k < parts.size(); ++k) means[k] = parts[k]->mean();
    const double centre = combine(means);
    return {centre, block_standard_error(values)};  // NaN below two blocks
  }
  std::pair<double, double> mean_and_error() const {
    return mean_and_error({this}, [](const std::vector<double>& m) { return m[0]; });
  }

  /// More blocks after the last (a lengthened window); the existing ones keep their sums.
  void extend(std::size_t blocks) {
    if (blocks <= sums_.size()) return;
    sums_.resize(blocks, 0.0);
    counts_.resize(blocks, 0);
  }

  // Checkpointing.
  const std::vector<double>& sums() const { return sums_; }
  const std::vector<std::int64_t>& counts() const { return counts_; }
  void restore(std::vector<double> sums, std::vector<std::int64_t> counts) {
    sums_ = std::move(sums);
    counts_ = std::move(counts);
  }

 private:
  std::vector<double> sums_;
  std::vector<std::int64_t> counts_;
};

}  // namespace shearcell
