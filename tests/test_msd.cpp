// MsdAccumulator: exact curves on synthetic trajectories, agreement with the direct O(T^2)
// reference, the diffusivity fit and its block error, the crossover, thread-count independence and
// bit-identical checkpoint/resume.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/analysis/msd.h"
#include "src/engine/state_archive.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shearcell {
namespace {

/// The accumulator's checkpoint fields under `prefix`, as a run's checkpoint holds them.
io::CheckpointData saved_checkpoint(MsdAccumulator& msd, const std::string& prefix) {
  io::CheckpointData data;
  SavingArchive saving(data);
  msd.visit(saving, prefix);
  return data;
}

// Trajectories stored sample-major: dy[n * grains + i].
struct Trajectories {
  std::size_t grains = 0;
  std::size_t samples = 0;
  std::vector<double> dy;
  std::span<const double> sample(std::size_t n) const {
    return std::span<const double>(dy).subspan(n * grains, grains);
  }
};

// Independent Gaussian steps of variance 2 D dt per sample, plus a common drift of the packing.
Trajectories random_walk(std::size_t grains, std::size_t samples, double diffusivity, double dt,
                         double drift_per_sample, std::uint64_t seed) {
  Trajectories t{grains, samples, std::vector<double>(grains * samples)};
  std::mt19937_64 generator(seed);
  std::normal_distribution<double> step(0.0, std::sqrt(2.0 * diffusivity * dt));
  for (std::size_t n = 1; n < samples; ++n) {
    for (std::size_t i = 0; i < grains; ++i) {
      t.dy[n * grains + i] = t.dy[(n - 1) * grains + i] + step(generator) + drift_per_sample;
    }
  }
  return t;
}

MsdAccumulator feed(const Trajectories& t, const MsdOptions& options, double first_time = 0.0) {
  MsdAccumulator msd(t.grains, options);
  for (std::size_t n = 0; n < t.samples; ++n) {
    msd.add_sample(first_time + static_cast<double>(n) * options.sample_interval, t.sample(n));
  }
  return msd;
}

void expect_identical(const MsdResult& a, const MsdResult& b) {
  ASSERT_EQ(a.lag_time.size(), b.lag_time.size());
  for (std::size_t k = 0; k < a.msd.size(); ++k) {
    EXPECT_EQ(a.lag_time[k], b.lag_time[k]);
    EXPECT_EQ(a.msd[k], b.msd[k]) << "lag " << k;
    EXPECT_EQ(a.count[k], b.count[k]);
  }
  // Bit patterns, so that NaN equals NaN.
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  EXPECT_EQ(bits(a.diffusivity), bits(b.diffusivity));
  EXPECT_EQ(bits(a.intercept), bits(b.intercept));
  EXPECT_EQ(bits(a.diffusivity_err), bits(b.diffusivity_err));
  EXPECT_EQ(bits(a.crossover_strain), bits(b.crossover_strain));
  ASSERT_EQ(a.block_diffusivity.size(), b.block_diffusivity.size());
  for (std::size_t k = 0; k < a.block_diffusivity.size(); ++k) {
    EXPECT_EQ(bits(a.block_diffusivity[k]), bits(b.block_diffusivity[k]));
  }
}

TEST(Msd, LagsLogSpacedDistinctFromOneToTheWindow) {
  const auto lags = MsdAccumulator::log_spaced_lags(1000, 10);
  ASSERT_FALSE(lags.empty());
  EXPECT_EQ(lags.front(), 1);
  EXPECT_EQ(lags.back(), 1000);
  for (std::size_t k = 1; k < lags.size(); ++k) EXPECT_GT(lags[k], lags[k - 1]);
  // Rounding merges some of 10^(k/10) below 10 (1 2 3 4 5 6 8 10), then 10 per decade:
  // 13 16 20 25 32 40 50 63 79 100, 126 ... 794 1000.
  EXPECT_EQ(lags[1], 2);
  EXPECT_EQ(lags[6], 8);
  EXPECT_EQ(lags.size(), 28u);
  // A window that is not a tabulated lag is still the last lag.
  EXPECT_EQ(MsdAccumulator::log_spaced_lags(777, 10).back(), 777);
  EXPECT_EQ(MsdAccumulator::log_spaced_lags(1, 10), std::vector<std::int64_t>{1});
}

TEST(Msd, AccumulatorOriginStrideFromTheWindow) {
  MsdOptions options{.sample_interval = 0.05, .window_length = 500.0, .shear_rate = 0.01};
  const MsdAccumulator msd(10, options);
  // M = 10,000 samples, at most 200 origins: one every 50 samples.
  EXPECT_EQ(msd.origin_stride(), 50);
  EXPECT_EQ(msd.lag_samples().back(), 10000);
  options.window_length = 5.0;  // M = 100 <= 200: every sample is an origin
  EXPECT_EQ(MsdAccumulator(10, options).origin_stride(), 1);
}

TEST(Msd, AccumulatorBallisticIsExactlyVSquaredTSquared) {
  // Half the grains move up at v, half down: centre of mass at rest, every |dy| = v t. A common
  // drift of the whole packing is added and must disappear with the centre-of-mass subtraction.
  const std::size_t grains = 1030;  // more than two chunks, not a multiple of the chunk
  const double v = 0.37, dt = 0.1, drift = 0.9;
  MsdOptions options{.sample_interval = dt, .window_length = 30.0, .shear_rate = 0.5};
  MsdAccumulator msd(grains, options);
  std::vector<double> dy(grains);
  for (std::int64_t n = 0; n <= 300; ++n) {
    const double t = static_cast<double>(n) * dt;
    for (std::size_t i = 0; i < grains; ++i) dy[i] = (i % 2 == 0 ? v : -v) * t + drift * t;
    msd.add_sample(t, dy);
  }
  const MsdResult r = msd.result();
  ASSERT_EQ(r.lag_time.size(), msd.lag_samples().size());
  for (std::size_t k = 0; k < r.lag_time.size(); ++k) {
    const double expected = v * v * r.lag_time[k] * r.lag_time[k];
    EXPECT_NEAR(r.msd[k], expected, 1e-11 * expected) << "lag " << r.lag_time[k];
  }
  // Pure slope 2: no crossover.
  EXPECT_TRUE(std::isnan(r.crossover_strain));
  // M = 300 samples for at most 200 origins: stride 2; the longest lag has exactly one pair.
  EXPECT_EQ(msd.origin_stride(), 2);
  EXPECT_EQ(r.count.back(), 1);
}

TEST(Msd, AccumulatorAgreesWithTheDirectReference) {
  for (const std::size_t grains : {std::size_t{37}, std::size_t{1500}}) {
    for (const std::int64_t max_origins : {std::int64_t{40}, std::int64_t{1000}}) {
      const Trajectories t = random_walk(grains, 320, 0.2, 0.05, 0.01, 7 + grains);
      MsdOptions options{.sample_interval = 0.05, .window_length = 15.0, .shear_rate = 0.2};
      options.max_origins = max_origins;
      // 320 samples for a window of 300 intervals: the extra ones only complete pairs.
      const MsdAccumulator msd = feed(t, options, 3.0);
      const std::int64_t capacity = (300 - 1) / msd.origin_stride() + 1;
      std::vector<double> reference;
      std::vector<std::int64_t> reference_count;
      MsdAccumulator::direct_msd(t.dy, grains, msd.lag_samples(), msd.origin_stride(), capacity,
                                 reference, reference_count);
      const MsdResult r = msd.result();
      ASSERT_EQ(r.lag_time.size(), msd.lag_samples().size());
      for (std::size_t k = 0; k < r.msd.size(); ++k) {
        EXPECT_EQ(r.count[k], reference_count[k]) << grains << " grains, lag " << k;
        EXPECT_NEAR(r.msd[k], reference[k], 1e-12 * reference[k]) << grains << " grains, lag " << k;
      }
    }
  }
}

TEST(Msd, AccumulatorRandomWalkFitRecoversTheDiffusivity) {
  // D = 0.25 d^2 / t_i with gamma_dot = 1: lags above 2 t_i are fitted. The centre-of-mass
  // subtraction removes 1/N of the variance: the expected MSD is 2 D t (1 - 1/N).
  const std::size_t grains = 2000;
  const double diffusivity = 0.25;
  MsdOptions options{.sample_interval = 0.5, .window_length = 500.0, .shear_rate = 1.0};
  const Trajectories t = random_walk(grains, 1001, diffusivity, 0.5, 0.0, 2024);
  const MsdResult r = feed(t, options).result();
  const double expected = diffusivity * (1.0 - 1.0 / grains);
  ASSERT_EQ(r.block_diffusivity.size(), 5u);
  ASSERT_TRUE(std::isfinite(r.diffusivity_err));
  EXPECT_GT(r.diffusivity_err, 0.0);
  EXPECT_LT(r.diffusivity_err, 0.05 * expected);
  EXPECT_NEAR(r.diffusivity, expected, 4.0 * r.diffusivity_err);
  EXPECT_NEAR(r.diffusivity_through_origin, expected, 4.0 * r.diffusivity_err);
  for (const double block_d : r.block_diffusivity) EXPECT_NEAR(block_d, expected, 0.15 * expected);
  // Fitted over 2 < t <= T / 5 = 100 t_i.
  EXPECT_EQ(r.fit_from_time, 2.0);
  EXPECT_EQ(r.fit_until_time, 100.0);
  // Normal diffusion throughout: slope 1 from the first lag, never above 1.5.
  EXPECT_TRUE(std::isnan(r.crossover_strain));
  EXPECT_GT(r.fit_points, 5);
}

TEST(Msd, FitLineAndThroughOriginOnExactData) {
  const std::vector<double> time = {0.5, 1.0, 2.0, 3.0, 4.0, 6.0};
  std::vector<double> msd;
  for (const double t : time) msd.push_back(2.0 * 0.3 * t + 0.7);
  const DiffusivityFit fit = MsdAccumulator::fit_diffusivity(time, msd, 1.5);
  EXPECT_EQ(fit.points, 4);
  EXPECT_NEAR(fit.diffusivity, 0.3, 1e-14);
  EXPECT_NEAR(fit.intercept, 0.7, 1e-13);
  // Through the origin over t = 2, 3, 4, 6: sum(t msd) / (2 sum t^2).
  double tm = 0.0, tt = 0.0;
  for (std::size_t k = 2; k < time.size(); ++k) {
    tm += time[k] * msd[k];
    tt += time[k] * time[k];
  }
  EXPECT_NEAR(fit.diffusivity_through_origin, tm / tt / 2.0, 1e-14);
  EXPECT_TRUE(std::isnan(MsdAccumulator::fit_diffusivity(time, msd, 5.0).diffusivity));
  // An upper limit is inclusive: t = 2, 3, 4.
  const DiffusivityFit capped = MsdAccumulator::fit_diffusivity(time, msd, 1.5, 4.0);
  EXPECT_EQ(capped.points, 3);
  EXPECT_NEAR(capped.diffusivity, 0.3, 1e-14);
}

TEST(Msd, CrossoverLangevinCurveCrossesWhereItsSlopeIsOnePointFive) {
  // msd = 2 D (t - tau (1 - exp(-t / tau))): slope 2 at short times, 1 at long times.
  const double diffusivity = 0.1, tau = 0.8;
  const auto curve = [&](double t) {
    return 2.0 * diffusivity * (t - tau * (1.0 - std::exp(-t / tau)));
  };
  const auto slope = [&](double t) {
    const double e = 1.0 - std::exp(-t / tau);
    return t * e / (t - tau * e);
  };
  double low = 1e-3, high = 100.0;  // slope falls monotonically: bisect for 1.5
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(low * high);
    (slope(mid) > 1.5 ? low : high) = mid;
  }
  const double expected_time = std::sqrt(low * high);
  std::vector<double> time, msd;
  for (int k = 0; k <= 60; ++k) {
    time.push_back(1e-2 * std::pow(10.0, k / 15.0));
    msd.push_back(curve(time.back()));
  }
  const MsdCrossover crossover = MsdAccumulator::find_crossover(time, msd);
  EXPECT_NEAR(crossover.time, expected_time, 0.01 * expected_time);
  EXPECT_NEAR(crossover.msd, curve(expected_time), 0.02 * curve(expected_time));
}

TEST(Msd, AccumulatorCrossoverReportedInStrainUnits) {
  // Ballistic at speed v until each grain's steps decorrelate: a persistent random walk with a
  // persistence time; compare with find_crossover on the result's own curve.
  const std::size_t grains = 600;
  const double dt = 0.1, shear_rate = 0.5;
  Trajectories t{grains, 2001, std::vector<double>(grains * 2001)};
  std::mt19937_64 generator(5);
  std::normal_distribution<double> kick(0.0, 1.0);
  std::vector<double> velocity(grains);
  for (auto& v : velocity) v = kick(generator);
  const double keep = std::exp(-dt / 2.0);  // velocity memory of 2 t_i
  for (std::size_t n = 1; n < t.samples; ++n) {
    for (std::size_t i = 0; i < grains; ++i) {
      velocity[i] = keep * velocity[i] + std::sqrt(1.0 - keep * keep) * kick(generator);
      t.dy[n * grains + i] = t.dy[(n - 1) * grains + i] + velocity[i] * dt;
    }
  }
  MsdOptions options{.sample_interval = dt, .window_length = 200.0, .shear_rate = shear_rate};
  const MsdResult r = feed(t, options).result();
  const MsdCrossover crossover = MsdAccumulator::find_crossover(r.lag_time, r.msd);
  ASSERT_TRUE(std::isfinite(crossover.time));
  EXPECT_EQ(r.crossover_strain, crossover.time * shear_rate);
  EXPECT_EQ(r.crossover_msd, crossover.msd);
  // Of the order of the persistence time (2 t_i): between 0.5 and 8 t_i.
  EXPECT_GT(crossover.time, 0.5);
  EXPECT_LT(crossover.time, 8.0);
}

TEST(Msd, AccumulatorBitIdenticalForAnyThreadCount) {
#ifdef _OPENMP
  const Trajectories t = random_walk(3000, 220, 0.1, 0.1, 0.0, 99);
  MsdOptions options{.sample_interval = 0.1, .window_length = 20.0, .shear_rate = 2.0};
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const MsdResult one = feed(t, options).result();
  omp_set_num_threads(2);
  const MsdResult two = feed(t, options).result();
  omp_set_num_threads(threads);
  ASSERT_TRUE(std::isfinite(one.diffusivity_err));
  expect_identical(one, two);
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}

TEST(Msd, AccumulatorSaveLoadMidStreamIsBitIdentical) {
  const Trajectories t = random_walk(700, 410, 0.3, 0.1, 0.02, 11);
  MsdOptions options{.sample_interval = 0.1, .window_length = 40.0, .shear_rate = 2.0};
  const MsdResult uninterrupted = feed(t, options).result();
  ASSERT_TRUE(std::isfinite(uninterrupted.diffusivity_err));

  for (const std::size_t stop :
       {std::size_t{0}, std::size_t{1}, std::size_t{137}, std::size_t{400}}) {
    MsdAccumulator first(t.grains, options);
    for (std::size_t n = 0; n < stop; ++n) first.add_sample(n * 0.1, t.sample(n));
    const io::CheckpointData data = saved_checkpoint(first, "analysis/msd/");
    MsdAccumulator resumed(t.grains, options);
    LoadingArchive loading(data, "checkpoint.h5");
    resumed.visit(loading, "analysis/msd/");
    EXPECT_EQ(resumed.sample_count(), static_cast<std::int64_t>(stop));
    for (std::size_t n = stop; n < t.samples; ++n) resumed.add_sample(n * 0.1, t.sample(n));
    expect_identical(uninterrupted, resumed.result());
  }
}

TEST(Msd, LengthenedWindowPairsTheLongerWindowsOriginsWheneverItWasLengthened) {
  // A window of 300 intervals lengthened to 600, with 640 samples: the same lags, origins every
  // stride up to the new end, ten time blocks. Lengthening before the first sample, mid-stream or
  // after the old end's sample M (the last a finished run takes) gives one result.
  const Trajectories t = random_walk(600, 640, 0.2, 0.05, 0.01, 19);
  for (const std::int64_t max_origins : {std::int64_t{40}, std::int64_t{1000}}) {
    MsdOptions options{.sample_interval = 0.05, .window_length = 15.0, .shear_rate = 0.2};
    options.max_origins = max_origins;
    options.fit_from = 0.1;  // t > 0.5 t_i, inside a block of 3 t_i
    const MsdResult laid_out = feed(t, options).result();
    std::vector<MsdResult> lengthened;
    for (const std::size_t at :
         {std::size_t{0}, std::size_t{137}, std::size_t{300}, std::size_t{301}}) {
      MsdAccumulator msd(t.grains, options);
      for (std::size_t n = 0; n < t.samples; ++n) {
        if (n == at) msd.extend_window(2.0);
        msd.add_sample(static_cast<double>(n) * options.sample_interval, t.sample(n));
      }
      EXPECT_EQ(msd.extended_samples(), 600);
      lengthened.push_back(msd.result());
    }
    // Lengthened in two steps, 1.3 (6.5 blocks: 6 whole) and after its end 2: the same again.
    MsdAccumulator twice(t.grains, options);
    twice.extend_window(1.3);
    for (std::size_t n = 0; n < t.samples; ++n) {
      if (n == 391) {
        EXPECT_EQ(twice.result().block_diffusivity.size(), 6u) << "whole blocks only";
        twice.extend_window(2.0);
      }
      twice.add_sample(static_cast<double>(n) * options.sample_interval, t.sample(n));
    }
    lengthened.push_back(twice.result());
    for (std::size_t k = 1; k < lengthened.size(); ++k)
      expect_identical(lengthened.front(), lengthened[k]);
    const MsdResult& r = lengthened.front();
    ASSERT_EQ(r.lag_time.size(), laid_out.lag_time.size()) << "the lags stay as laid out";
    EXPECT_EQ(r.lag_time.back(), laid_out.lag_time.back());
    EXPECT_EQ(r.fit_until_time, laid_out.fit_until_time) << "and so does the fit range";
    EXPECT_EQ(r.block_diffusivity.size(), 10u) << "five blocks of the laid-out width, twice";
    EXPECT_TRUE(std::isfinite(r.diffusivity_err));

    MsdAccumulator probe(t.grains, options);
    probe.extend_window(2.0);
    const std::int64_t origins = (600 - 1) / probe.origin_stride() + 1;
    std::vector<double> reference;
    std::vector<std::int64_t> reference_count;
    MsdAccumulator::direct_msd(t.dy, t.grains, probe.lag_samples(), probe.origin_stride(), origins,
                               reference, reference_count);
    for (std::size_t k = 0; k < r.msd.size(); ++k) {
      EXPECT_EQ(r.count[k], reference_count[k]) << "lag " << k;
      EXPECT_GT(r.count[k], laid_out.count[k]) << "more origins at every lag, lag " << k;
      EXPECT_NEAR(r.msd[k], reference[k], 1e-12 * reference[k]) << "lag " << k;
    }
  }
}

TEST(Msd, LengthenedAccumulatorSaveLoadIsBitIdentical) {
  const Trajectories t = random_walk(300, 500, 0.3, 0.1, 0.02, 23);
  MsdOptions options{.sample_interval = 0.1, .window_length = 20.0, .shear_rate = 2.0};
  options.max_origins = 50;  // a ring of 50 origins, reused past sample 200
  MsdAccumulator straight(t.grains, options);
  straight.extend_window(2.5);
  for (std::size_t n = 0; n < t.samples; ++n) straight.add_sample(n * 0.1, t.sample(n));
  for (const std::size_t stop : {std::size_t{150}, std::size_t{333}}) {
    MsdAccumulator first(t.grains, options);
    first.extend_window(2.5);
    for (std::size_t n = 0; n < stop; ++n) first.add_sample(n * 0.1, t.sample(n));
    const io::CheckpointData data = saved_checkpoint(first, "analysis/msd/");
    MsdAccumulator resumed(t.grains, options);
    LoadingArchive loading(data, "checkpoint.h5");
    EXPECT_THROW(resumed.visit(loading, "analysis/msd/"), std::invalid_argument)
        << "a lengthened layout loads only into an accumulator lengthened alike";
    MsdAccumulator alike(t.grains, options);
    alike.extend_window(2.5);
    alike.visit(loading, "analysis/msd/");
    for (std::size_t n = stop; n < t.samples; ++n) alike.add_sample(n * 0.1, t.sample(n));
    expect_identical(straight.result(), alike.result());
  }
  EXPECT_THROW(straight.extend_window(0.5), std::invalid_argument);
}

TEST(Msd, AccumulatorRejectsMisuse) {
  MsdOptions options{.sample_interval = 0.1, .window_length = 10.0, .shear_rate = 1.0};
  MsdAccumulator msd(4, options);
  const std::vector<double> dy(4, 0.0), wrong_size(3, 0.0);
  EXPECT_THROW(msd.add_sample(0.0, wrong_size), std::invalid_argument);
  msd.add_sample(0.0, dy);
  EXPECT_THROW(msd.add_sample(0.2, dy), std::invalid_argument);  // a sample was skipped
  msd.add_sample(0.1, dy);

  const io::CheckpointData data = saved_checkpoint(msd, "m/");
  LoadingArchive loading(data, "checkpoint.h5");
  MsdAccumulator other_grains(5, options);
  EXPECT_THROW(other_grains.visit(loading, "m/"), std::invalid_argument);
  MsdAccumulator other_prefix(4, options);
  EXPECT_THROW(other_prefix.visit(loading, "x/"), InputError);  // missing keys

  options.sample_interval = 0.0;
  EXPECT_THROW(MsdAccumulator(4, options), std::invalid_argument);
  options.sample_interval = 1.0;
  options.window_length = 0.2;
  EXPECT_THROW(MsdAccumulator(4, options), std::invalid_argument);
}

}  // namespace
}  // namespace shearcell
