// The steady-state rule of src/engine/steady_state.h on series with a known answer: MSER finds a
// step's end, the trend test sees a drift larger than the noise and ignores one smaller, and the
// detector waits through a slow exponential relaxation until its drift is below the noise.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "src/engine/steady_state.h"

namespace shearcell {
namespace {

std::vector<double> noise(std::size_t n, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<double> v(n);
  for (auto& x : v) x = g(rng);
  return v;
}

TEST(SteadyState, MserFindsTheEndOfAStep) {
  // Ten blocks far off, then forty at the steady value.
  auto x = noise(50, 0.01, 1);
  for (std::size_t i = 0; i < 10; ++i) x[i] += 1.0;
  EXPECT_EQ(mser_truncation(x, 6), 10u);
}

TEST(SteadyState, MserKeepsAStationarySeriesWhole) {
  int kept_whole = 0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const auto x = noise(40, 1.0, seed);
    const std::size_t k = mser_truncation(x, 6);
    EXPECT_LE(2 * k, x.size()) << "seed " << seed;
    if (k < 5) ++kept_whole;
  }
  EXPECT_GE(kept_whole, 30);  // white noise is mostly kept whole
}

TEST(SteadyState, MserOfAShortSeriesIsZero) {
  EXPECT_EQ(mser_truncation({1, 2, 3}, 6), 0u);
}

TEST(SteadyState, TrendTestSeesADriftAboveTheNoise) {
  // A drift of 10 noise deviations over 20 blocks: the slope is many of its errors.
  auto x = noise(20, 1.0, 3);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] += 0.5 * static_cast<double>(i);
  const TrendEstimate t = fit_trend(x, 0, 0.9);
  EXPECT_NEAR(t.slope, 0.5, 0.15);
  EXPECT_GT(std::fabs(t.slope), 2.0 * t.slope_error);
}

TEST(SteadyState, TrendTestPassesWhiteNoiseAtItsLevel) {
  // |slope| <= 2 standard errors for about 95 % of white-noise series (t-distribution with few
  // degrees of freedom and the AR(1) inflation make it somewhat more).
  int passed = 0;
  const int trials = 400;
  for (int seed = 0; seed < trials; ++seed) {
    const auto x = noise(16, 1.0, 100 + static_cast<std::uint64_t>(seed));
    const TrendEstimate t = fit_trend(x, 0, 0.9);
    if (std::fabs(t.slope) <= 2.0 * t.slope_error) ++passed;
  }
  EXPECT_GT(passed, trials * 88 / 100);
}

TEST(SteadyState, CorrelatedNoiseInflatesTheSlopeError) {
  // An AR(1) series with r = 0.7: the naive error would call drifts significant far too often.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  int passed = 0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> x(24);
    double v = g(rng);
    for (auto& e : x) {
      v = 0.7 * v + std::sqrt(1 - 0.49) * g(rng);
      e = v;
    }
    const TrendEstimate t = fit_trend(x, 0, 0.9);
    EXPECT_GE(t.lag1_correlation, 0.0);
    if (std::fabs(t.slope) <= 2.0 * t.slope_error) ++passed;
  }
  EXPECT_GT(passed, trials * 75 / 100);
}

/// Feeds a detector blocks of a packing series phi(block) with friction 0.3 + noise, one sample
/// each; returns the block count at which it declares steady state (or -1 within max_blocks).
template <class Phi>
long long blocks_until_steady(Phi phi, double sigma, std::uint64_t seed, long long max_blocks) {
  SteadyStateDetector d;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  for (long long b = 0; b < max_blocks; ++b) {
    d.add(phi(b) + g(rng), -(0.3 + g(rng)), 1.0);
    if (d.close_block()) return b + 1;
  }
  return -1;
}

TEST(SteadyState, AFlatSeriesIsSteadyAtTheFirstDecision) {
  int at_first = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const long long b = blocks_until_steady([](long long) { return 0.8; }, 0.005, seed, 80);
    ASSERT_GT(b, 0) << "seed " << seed;
    EXPECT_GE(b, SteadyStateRule{}.min_blocks);
    if (b <= SteadyStateRule{}.min_blocks + 4) ++at_first;
  }
  EXPECT_GE(at_first, 16);
}

TEST(SteadyState, ASlowRelaxationIsNotCutShort) {
  // phi relaxes as 0.84 - 0.06 (1 - exp(-b / tau)) with a block noise of 0.002: an offset of 30
  // noise deviations relaxing over tau = 4, 12 and 24 blocks (1, 3 and 6 strains). What is left of
  // it when the detector declares steady state must be below the noise.
  for (const double tau : {4.0, 12.0, 24.0}) {
    for (std::uint64_t seed = 1; seed <= 30; ++seed) {
      auto phi = [tau](long long b) {
        return 0.84 - 0.06 * (1 - std::exp(-static_cast<double>(b) / tau));
      };
      const long long b = blocks_until_steady(phi, 0.002, seed, 2000);
      ASSERT_GT(b, 0) << "seed " << seed;
      const double remaining = 0.06 * std::exp(-static_cast<double>(b) / tau);
      EXPECT_LT(remaining, 0.002) << "tau " << tau << ", seed " << seed << ": steady at block "
                                  << b;
    }
  }
}

}  // namespace
}  // namespace shearcell
