#include "src/engine/steady_state.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shearcell {

std::size_t mser_truncation(const std::vector<double>& series, std::size_t min_tail) {
  const std::size_t n = series.size();
  if (min_tail == 0) min_tail = 1;
  if (n <= min_tail) return 0;
  // Candidates only in the first half: MSER's statistic is noisy where few blocks remain, and
  // there it finds spurious minima in a stationary series.
  const std::size_t last = std::min(n / 2, n - min_tail);
  // Sums over the tail, built from the end so that each candidate k costs O(1).
  double sum = 0, sum_sq = 0;
  std::size_t best = 0;
  double best_value = std::numeric_limits<double>::infinity();
  std::vector<double> values(last + 1);
  for (std::size_t i = n; i-- > 0;) {
    sum += series[i];
    sum_sq += series[i] * series[i];
    const std::size_t m = n - i;
    if (i <= last) {
      const double mean = sum / static_cast<double>(m);
      const double squares = std::max(0.0, sum_sq - static_cast<double>(m) * mean * mean);
      values[i] = squares / (static_cast<double>(m) * static_cast<double>(m));
    }
  }
  for (std::size_t k = 0; k < values.size(); ++k)
    if (values[k] < best_value) {
      best_value = values[k];
      best = k;
    }
  return best;
}

TrendEstimate fit_trend(const std::vector<double>& series, std::size_t first,
                        double max_lag1_correlation) {
  TrendEstimate t;
  const std::size_t n = series.size();
  if (first + 3 > n) {
    t.slope_error = t.residual_deviation = std::numeric_limits<double>::infinity();
    return t;
  }
  const auto m = static_cast<double>(n - first);
  const double t_mean = (m - 1) / 2.0;
  double x_mean = 0;
  for (std::size_t i = first; i < n; ++i) x_mean += series[i];
  x_mean /= m;
  double stt = 0, stx = 0;
  for (std::size_t i = first; i < n; ++i) {
    const double dt = static_cast<double>(i - first) - t_mean;
    stt += dt * dt;
    stx += dt * (series[i] - x_mean);
  }
  t.slope = stx / stt;
  std::vector<double> residual(n - first);
  double rss = 0;
  for (std::size_t i = first; i < n; ++i) {
    const double r = series[i] - x_mean - t.slope * (static_cast<double>(i - first) - t_mean);
    residual[i - first] = r;
    rss += r * r;
  }
  double lag1 = 0;
  for (std::size_t i = 1; i < residual.size(); ++i) lag1 += residual[i] * residual[i - 1];
  t.lag1_correlation = rss > 0 ? std::clamp(lag1 / rss, 0.0, max_lag1_correlation) : 0.0;
  const double inflation = std::sqrt((1 + t.lag1_correlation) / (1 - t.lag1_correlation));
  t.residual_deviation = std::sqrt(rss / (m - 2)) * inflation;
  t.slope_error = t.residual_deviation / std::sqrt(stt);
  t.drift = std::fabs(t.slope) * (m - 1);
  return t;
}

bool SteadyStateDetector::series_is_steady(const std::vector<double>& series,
                                           std::size_t* truncation) const {
  const std::size_t n = series.size();
  const auto min_tail = static_cast<std::size_t>(rule_.min_tail_blocks);
  const std::size_t k = mser_truncation(series, min_tail);
  *truncation = k;
  if (n - k < min_tail) return false;
  const TrendEstimate trend = fit_trend(series, k, rule_.max_lag1_correlation);
  return std::fabs(trend.slope) <= rule_.trend_z * trend.slope_error &&
         trend.drift <= rule_.max_drift * trend.residual_deviation;
}

bool SteadyStateDetector::close_block() {
  if (block_count_ > 0) {
    packing_.push_back(block_packing_ / block_count_);
    friction_.push_back(block_stress_yy_ != 0 ? -block_stress_xy_ / block_stress_yy_ : 0.0);
  } else {
    // A block without samples (a block shorter than the sample interval) repeats the last means.
    packing_.push_back(packing_.empty() ? 0.0 : packing_.back());
    friction_.push_back(friction_.empty() ? 0.0 : friction_.back());
  }
  block_packing_ = block_stress_xy_ = block_stress_yy_ = block_count_ = 0;
  if (static_cast<std::int64_t>(packing_.size()) < rule_.min_blocks) return false;
  std::size_t k_packing = 0, k_friction = 0;
  const bool packing_steady = series_is_steady(packing_, &k_packing);
  const bool friction_steady = series_is_steady(friction_, &k_friction);
  truncation_block_ = static_cast<std::int64_t>(std::max(k_packing, k_friction));
  return packing_steady && friction_steady;
}

}  // namespace shearcell
