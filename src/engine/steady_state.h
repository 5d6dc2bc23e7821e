#pragma once
// When the transient of a sheared scene ends: a statistical rule whose thresholds scale with the
// scene's own noise, so that a small noisy cell and a large quiet one are judged alike.
//
// The shear phase is cut into blocks of `block_strain`; each block contributes its mean packing
// fraction phi and its effective friction mu = -sum sigma_xy / sum sigma_yy. After every block, for
// each of the two series x_0..x_{n-1}:
//  1. MSER (the marginal standard error rule, White 1997): the truncation k* minimises
//     sum_{i>=k} (x_i - mean_k)^2 / (n - k)^2 over k <= n / 2 (and k <= n - min_tail_blocks);
//     the first-half bound is the usual one, as the statistic is noisy where few blocks remain.
//  2. A trend test on the retained tail x_{k*}..x_{n-1} (m blocks): its least-squares slope b must
//     not differ from zero by more than `trend_z` standard errors, and the drift it implies across
//     the tail, |b| (m - 1), must not exceed `max_drift` times the blocks' own scatter about the
//     line. The errors are inflated by the residuals' lag-one autocorrelation r (the factor
//     sqrt((1 + r) / (1 - r)) of an AR(1) series), so that correlated blocks do not make a drift
//     look significant.
// The flow is steady once both series pass; `run.steady_strain_max` caps the wait. The first test
// alone is passed by chance, sooner or later, while a slow relaxation is still under way (it is
// judged again after every block); the second asks that what is left of the drift be below the
// noise, which a fluctuating steady series meets within a few blocks and a relaxing one does not.
// Measured on synthetic series (tests/test_steady_state.cpp) and on the shipped scenes
// (ARCHITECTURE.md).
#include <cstdint>
#include <string>
#include <vector>

namespace shearcell {

/// The rule's thresholds, in one place.
struct SteadyStateRule {
  double block_strain = 0.25;         ///< strain per block mean
  std::int64_t min_blocks = 8;        ///< no decision before this many blocks (2 strains)
  std::int64_t min_tail_blocks = 6;   ///< the retained tail holds at least this many blocks
  double trend_z = 2.0;               ///< slope allowed, in its standard errors
  double max_drift = 1.0;             ///< drift across the tail allowed, in block deviations
  double max_lag1_correlation = 0.9;  ///< cap on the AR(1) inflation (a factor of at most 4.4)
};

/// MSER truncation of a series: the k in [0, min(n / 2, n - min_tail)] minimising the tail's
/// variance over its length squared (ties: the smallest k). Returns 0 for a series shorter than
/// min_tail + 1.
std::size_t mser_truncation(const std::vector<double>& series, std::size_t min_tail);

/// The least-squares line through x_first..x_{n-1}: slope (per block), its standard error and the
/// residuals' deviation (both inflated for the residuals' lag-one autocorrelation), and the drift
/// |slope| (m - 1) across the m blocks.
struct TrendEstimate {
  double slope = 0, slope_error = 0, residual_deviation = 0, drift = 0, lag1_correlation = 0;
};
TrendEstimate fit_trend(const std::vector<double>& series, std::size_t first,
                        double max_lag1_correlation);

class SteadyStateDetector {
 public:
  explicit SteadyStateDetector(SteadyStateRule rule = {}) : rule_(rule) {}

  /// One stress sample of the shear phase.
  void add(double packing_fraction, double stress_xy, double stress_yy) {
    block_packing_ += packing_fraction;
    block_stress_xy_ += stress_xy;
    block_stress_yy_ += stress_yy;
    block_count_ += 1;
  }
  /// Strain at which the current block ends.
  double next_block_end() const {
    return static_cast<double>(packing_.size() + 1) * rule_.block_strain;
  }
  /// Closes the current block (call once the strain reaches next_block_end()) and judges the
  /// series; returns true once the flow is steady.
  bool close_block();
  /// Where MSER put the end of the transient at the last decision (strain from the shear start).
  double truncation_strain() const {
    return static_cast<double>(truncation_block_) * rule_.block_strain;
  }
  std::size_t blocks() const { return packing_.size(); }
  const std::vector<double>& packing_series() const { return packing_; }
  const std::vector<double>& friction_series() const { return friction_; }
  const SteadyStateRule& rule() const { return rule_; }

  template <class A>
  void visit(A& a, const std::string& prefix) {
    a.reals(prefix + "packing", packing_);
    a.reals(prefix + "friction", friction_);
    a.real(prefix + "block_packing", block_packing_);
    a.real(prefix + "block_stress_xy", block_stress_xy_);
    a.real(prefix + "block_stress_yy", block_stress_yy_);
    a.real(prefix + "block_count", block_count_);
    a.integer(prefix + "truncation_block", truncation_block_);
  }

 private:
  /// True when the series passes MSER and the trend test; sets *truncation to its k*.
  bool series_is_steady(const std::vector<double>& series, std::size_t* truncation) const;

  SteadyStateRule rule_;
  std::vector<double> packing_, friction_;  ///< one mean per closed block
  double block_packing_ = 0, block_stress_xy_ = 0, block_stress_yy_ = 0, block_count_ = 0;
  std::int64_t truncation_block_ = 0;
};

}  // namespace shearcell
