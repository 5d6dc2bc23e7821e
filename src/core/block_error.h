#pragma once
// The standard error of a mean from block values: one value per block (a block mean, or a figure
// fitted on one block), the blocks taken as independent samples. The one copy of the rule, shared
// by the driver's block statistics (src/engine/block_statistics.h), the MSD and g(r) analyses and
// the tests that check against them.
#include <cmath>
#include <cstddef>
#include <span>

namespace shearcell {

/// n block values reduced to their mean and the sum of their squared deviations from it, both
/// summed in the order of the values.
struct BlockSpread {
  std::size_t count = 0;
  double mean = NAN;
  double squares = 0;  ///< sum over the values of (value - mean)^2

  /// The standard error of the mean, sqrt(s^2 / n) with s^2 = squares / (n - 1) the sample
  /// variance; NaN for fewer than two values. The driver's block errors (summary.json's *_err).
  double standard_error() const {
    if (count < 2) return NAN;
    const double variance = squares / static_cast<double>(count - 1);
    return std::sqrt(variance / static_cast<double>(count));
  }
  /// The same quantity rounded as sqrt(s^2) / sqrt(n), as the MSD and g(r) analyses have always
  /// formed it (diffusivity_err, vortex_size_err). It differs from standard_error() in the last
  /// bit for about 40 % of inputs, so the two stay apart until those results may change.
  double standard_error_split_root() const {
    if (count < 2) return NAN;
    return std::sqrt(squares / static_cast<double>(count - 1)) /
           std::sqrt(static_cast<double>(count));
  }
};

namespace block_error_detail {
template <class Keep>
BlockSpread spread_of(std::span<const double> values, const Keep& keep) {
  BlockSpread s;
  double sum = 0;
  for (const double v : values) {
    if (!keep(v)) continue;
    sum += v;
    ++s.count;
  }
  if (s.count == 0) return s;
  s.mean = sum / static_cast<double>(s.count);
  for (const double v : values)
    if (keep(v)) s.squares += (v - s.mean) * (v - s.mean);
  return s;
}
}  // namespace block_error_detail

/// The spread of `values`, in their order.
inline BlockSpread block_spread(std::span<const double> values) {
  return block_error_detail::spread_of(values, [](double) { return true; });
}

/// The spread of the finite ones among `values` (a block without a result holds NaN).
inline BlockSpread finite_block_spread(std::span<const double> values) {
  return block_error_detail::spread_of(values, [](double v) { return std::isfinite(v); });
}

/// The standard error of the mean of `values` (BlockSpread::standard_error).
inline double block_standard_error(std::span<const double> values) {
  return block_spread(values).standard_error();
}

}  // namespace shearcell
