#include "src/analysis/msd.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "src/core/block_error.h"

namespace shearcell {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Grains per chunk. Chunk boundaries depend on the grain count only, and chunk sums are added in
// chunk order, so the MSD is bit-identical for every thread count.
constexpr std::size_t kChunkGrains = 512;
// Below this many grain-pair terms per sample (about 4 completed pairs at N = 14,600, ~40 us of
// work) a parallel region's fork/join costs about what it saves; typical samples complete 0 or 1
// pair and stay serial.
constexpr std::size_t kParallelTerms = 65536;

// Sum over [begin, end) of (current - origin - shift)^power, power 1 or 2, in four fixed lanes:
// a fixed association (reproducible) whose independent lanes the compiler may keep in SIMD lanes.
template <int power>
double lane_sum(const double* current, const double* origin, std::size_t begin, std::size_t end,
                double shift) {
  double lane[4] = {0.0, 0.0, 0.0, 0.0};
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) {
    for (int l = 0; l < 4; ++l) {
      const double displacement = current[i + l] - origin[i + l] - shift;
      lane[l] += power == 1 ? displacement : displacement * displacement;
    }
  }
  for (int l = 0; i < end; ++i, ++l) {
    const double displacement = current[i] - origin[i] - shift;
    lane[l] += power == 1 ? displacement : displacement * displacement;
  }
  return (lane[0] + lane[1]) + (lane[2] + lane[3]);
}

}  // namespace

MsdAccumulator::MsdAccumulator(std::size_t grain_count, const MsdOptions& options)
    : grain_count_(grain_count), options_(options) {
  if (!(options.sample_interval > 0.0) || !std::isfinite(options.sample_interval)) {
    throw std::invalid_argument("MSD: sample_interval must be positive");
  }
  if (!(options.shear_rate > 0.0)) throw std::invalid_argument("MSD: shear_rate must be positive");
  if (options.max_origins < 1 || options.lags_per_decade < 1 || options.blocks < 1) {
    throw std::invalid_argument("MSD: max_origins, lags_per_decade and blocks must be >= 1");
  }
  const double window_in_samples = options.window_length / options.sample_interval;
  if (!(window_in_samples >= 0.5) || !std::isfinite(window_in_samples)) {
    throw std::invalid_argument("MSD: window_length must span at least one sample_interval");
  }
  window_samples_ = std::llround(window_in_samples);
  origin_stride_ =
      std::max<std::int64_t>(1, (window_samples_ + options.max_origins - 1) / options.max_origins);
  // Origins at 0, s, 2 s, ... up to the last sample that still has a partner inside the window.
  origin_capacity_ = (window_samples_ - 1) / origin_stride_ + 1;
  extended_samples_ = window_samples_;
  origin_limit_ = origin_capacity_;
  lag_samples_ = log_spaced_lags(window_samples_, options.lags_per_decade);

  const std::int64_t blocks = options.blocks;
  for (std::int64_t b = 0; b < blocks; ++b) {
    block_start_.push_back(b * window_samples_ / blocks);
    block_end_.push_back((b + 1) * window_samples_ / blocks);
  }
  block_samples_ = window_samples_;
  for (std::int64_t b = 0; b < blocks; ++b) {
    block_samples_ = std::min(block_samples_, block_end_[b] - block_start_[b]);
  }

  const std::size_t lags = lag_samples_.size();
  lag_sum_.assign(lags, 0.0);
  lag_count_.assign(lags, 0);
  block_sum_.assign(static_cast<std::size_t>(blocks) * lags, 0.0);
  block_count_.assign(static_cast<std::size_t>(blocks) * lags, 0);
  // Reserved now so that add_sample never reallocates: a sample completes at most one pair per lag.
  // The origin store is only reserved; its pages are touched as origins arrive.
  origin_dy_.reserve(static_cast<std::size_t>(origin_capacity_) * grain_count_);
  pair_lag_.reserve(lags);
  pair_origin_.reserve(lags);
  const std::size_t chunks = (grain_count_ + kChunkGrains - 1) / kChunkGrains;
  chunk_partial_.reserve(2 * std::max<std::size_t>(1, chunks) * lags);
}

void MsdAccumulator::extend_window(double factor) {
  if (!(factor >= 1.0) || !std::isfinite(factor))
    throw std::invalid_argument("MSD: a window can only be lengthened (factor >= 1)");
  const std::int64_t samples = std::llround(static_cast<double>(window_samples_) * factor);
  if (samples <= extended_samples_) return;
  extended_samples_ = samples;
  origin_limit_ = (extended_samples_ - 1) / origin_stride_ + 1;
  // Blocks of the laid-out pattern, as many as start inside the lengthened window: one that ends
  // past it gathers its pairs for a later lengthening but enters no error until it is whole.
  const auto laid_out = static_cast<std::int64_t>(options_.blocks);
  const std::int64_t blocks =
      (extended_samples_ * laid_out + window_samples_ - 1) / window_samples_;
  for (auto b = static_cast<std::int64_t>(block_start_.size()); b < blocks; ++b) {
    block_start_.push_back(b * window_samples_ / laid_out);
    block_end_.push_back((b + 1) * window_samples_ / laid_out);
  }
  const std::size_t cells = block_start_.size() * lag_samples_.size();
  block_sum_.resize(cells, 0.0);
  block_count_.resize(cells, 0);
}

void MsdAccumulator::add_sample(double time, std::span<const double> dy_unwrapped_by_id) {
  if (dy_unwrapped_by_id.size() != grain_count_) {
    throw std::invalid_argument("MSD: add_sample got " + std::to_string(dy_unwrapped_by_id.size()) +
                                " displacements for " + std::to_string(grain_count_) + " grains");
  }
  const std::int64_t sample = sample_count_;
  if (sample == 0) {
    first_time_ = time;
  } else {
    // Lags are counted in samples, so a missed or doubled sample would silently shift them.
    const double expected = first_time_ + static_cast<double>(sample) * options_.sample_interval;
    if (!(std::abs(time - expected) <= 0.01 * options_.sample_interval)) {
      throw std::invalid_argument("MSD: sample " + std::to_string(sample) + " at time " +
                                  std::to_string(time) + ", expected " + std::to_string(expected));
    }
  }

  // Pairs this sample completes: a stored origin exactly one tabulated lag back.
  pair_lag_.clear();
  pair_origin_.clear();
  for (std::size_t k = 0; k < lag_samples_.size(); ++k) {
    const std::int64_t origin_sample = sample - lag_samples_[k];
    if (origin_sample < 0) break;  // lags ascend: every later one reaches back further
    if (origin_sample % origin_stride_ != 0) continue;
    const std::int64_t origin = origin_sample / origin_stride_;
    // Only the window's origins pair (the ring also holds those taken past its end, which a
    // lengthened window uses); a lag of at most M never reaches an overwritten one.
    if (origin >= stored_origins_ || origin >= origin_limit_ ||
        origin < stored_origins_ - origin_capacity_)
      continue;
    pair_lag_.push_back(static_cast<std::int64_t>(k));
    pair_origin_.push_back(origin);
  }
  process_pairs(dy_unwrapped_by_id);

  // Every s-th sample is an origin, in the ring: past the window's origins too, so that a window
  // lengthened after its end has every origin it would have had if lengthened before.
  if (sample % origin_stride_ == 0) {
    if (stored_origins_ < origin_capacity_) {
      origin_dy_.insert(origin_dy_.end(), dy_unwrapped_by_id.begin(), dy_unwrapped_by_id.end());
    } else {  // the slot of the origin the longest lag has passed (M <= capacity s)
      const auto slot = static_cast<std::size_t>(stored_origins_ % origin_capacity_);
      std::copy(dy_unwrapped_by_id.begin(), dy_unwrapped_by_id.end(),
                origin_dy_.begin() + static_cast<std::ptrdiff_t>(slot * grain_count_));
    }
    ++stored_origins_;
  }
  ++sample_count_;
}

void MsdAccumulator::process_pairs(std::span<const double> dy) {
  const std::size_t pairs = pair_lag_.size();
  if (pairs == 0 || grain_count_ == 0) return;
  const std::size_t grains = grain_count_;
  const std::size_t chunks = (grains + kChunkGrains - 1) / kChunkGrains;
  // [chunk][pair][0]: sum of displacements, [1]: sum of squares about the chunk's own mean.
  chunk_partial_.resize(2 * chunks * pairs);
  const double* current = dy.data();

  // Each chunk reduces itself in two cache-hot passes (its mean, then squares about it); chunks
  // are merged below with the parallel-axis rule. That is as stable as a global two-pass (no
  // sum(dy^2) - N <dy>^2 cancellation when the packing drifts as a whole) and needs one barrier.
#pragma omp parallel for schedule(static) if (grains * pairs >= kParallelTerms)
  for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
    const std::size_t begin = chunk * kChunkGrains;
    const std::size_t end = std::min(grains, begin + kChunkGrains);
    const double chunk_grains = static_cast<double>(end - begin);
    for (std::size_t p = 0; p < pairs; ++p) {
      const double* origin =
          origin_dy_.data() + static_cast<std::size_t>(pair_origin_[p] % origin_capacity_) * grains;
      const double sum = lane_sum<1>(current, origin, begin, end, 0.0);
      double* partial = chunk_partial_.data() + 2 * (chunk * pairs + p);
      partial[0] = sum;
      partial[1] = lane_sum<2>(current, origin, begin, end, sum / chunk_grains);
    }
  }

  const std::size_t lags = lag_samples_.size();
  const double inverse_grains = 1.0 / static_cast<double>(grains);
  for (std::size_t p = 0; p < pairs; ++p) {
    double sum = 0.0;
    for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
      sum += chunk_partial_[2 * (chunk * pairs + p)];
    }
    const double mean = sum * inverse_grains;
    double squares = 0.0;
    for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
      const std::size_t begin = chunk * kChunkGrains;
      const double chunk_grains =
          static_cast<double>(std::min(grains, begin + kChunkGrains) - begin);
      const double* partial = chunk_partial_.data() + 2 * (chunk * pairs + p);
      const double offset = partial[0] / chunk_grains - mean;
      squares += partial[1] + chunk_grains * offset * offset;
    }
    const double pair_msd = squares * inverse_grains;
    const auto lag = static_cast<std::size_t>(pair_lag_[p]);
    lag_sum_[lag] += pair_msd;
    ++lag_count_[lag];

    // The time block that holds the origin; the pair counts for it only if it ends inside too.
    const std::int64_t origin_sample = pair_origin_[p] * origin_stride_;
    const std::int64_t end_sample = origin_sample + lag_samples_[lag];
    for (std::size_t b = block_start_.size(); b-- > 0;) {
      if (block_start_[b] <= origin_sample) {
        if (end_sample <= block_end_[b]) {
          block_sum_[b * lags + lag] += pair_msd;
          ++block_count_[b * lags + lag];
        }
        break;
      }
    }
  }
}

MsdResult MsdAccumulator::result() const {
  MsdResult out;
  const std::size_t lags = lag_samples_.size();
  for (std::size_t k = 0; k < lags; ++k) {
    if (lag_count_[k] == 0) continue;
    out.lag_time.push_back(static_cast<double>(lag_samples_[k]) * options_.sample_interval);
    out.msd.push_back(lag_sum_[k] / static_cast<double>(lag_count_[k]));
    out.count.push_back(lag_count_[k]);
  }
  const double fit_from_time = options_.fit_from / options_.shear_rate;
  // The block length as the same product as the lag times, so the longest block lag is included.
  const double fit_until_time = static_cast<double>(block_samples_) * options_.sample_interval;
  out.fit_from_time = fit_from_time;
  out.fit_until_time = fit_until_time;
  const DiffusivityFit fit = fit_diffusivity(out.lag_time, out.msd, fit_from_time, fit_until_time);
  out.diffusivity = fit.diffusivity;
  out.intercept = fit.intercept;
  out.diffusivity_through_origin = fit.diffusivity_through_origin;
  out.fit_points = fit.points;

  std::vector<double> block_time, block_msd;
  bool all_blocks_fitted = true;
  for (std::size_t b = 0; b < block_start_.size(); ++b) {
    if (block_end_[b] > extended_samples_) break;  // not whole yet (a lengthened window)
    block_time.clear();
    block_msd.clear();
    for (std::size_t k = 0; k < lags; ++k) {
      const std::int64_t count = block_count_[b * lags + k];
      if (count == 0) continue;
      block_time.push_back(static_cast<double>(lag_samples_[k]) * options_.sample_interval);
      block_msd.push_back(block_sum_[b * lags + k] / static_cast<double>(count));
    }
    const double block_d =
        fit_diffusivity(block_time, block_msd, fit_from_time, fit_until_time).diffusivity;
    out.block_diffusivity.push_back(block_d);
    all_blocks_fitted = all_blocks_fitted && std::isfinite(block_d);
  }
  out.diffusivity_err = all_blocks_fitted
                            ? block_spread(out.block_diffusivity).standard_error_split_root()
                            : kNaN;  // also NaN below two blocks

  const MsdCrossover crossover = find_crossover(out.lag_time, out.msd);
  out.crossover_strain = crossover.time * options_.shear_rate;
  out.crossover_msd = crossover.msd;
  return out;
}

std::vector<std::int64_t> MsdAccumulator::checkpoint_layout() const {
  std::vector<std::int64_t> layout = {static_cast<std::int64_t>(grain_count_),
                                      window_samples_,
                                      origin_stride_,
                                      origin_capacity_,
                                      static_cast<std::int64_t>(lag_samples_.size()),
                                      static_cast<std::int64_t>(block_start_.size())};
  if (extended_samples_ != window_samples_) layout.push_back(extended_samples_);
  return layout;
}

void MsdAccumulator::check_checkpoint_layout(const std::vector<std::int64_t>& layout) const {
  if (layout != checkpoint_layout()) {
    throw std::invalid_argument(
        "MSD checkpoint: grain count, window, origins, lags or blocks "
        "differ from this run's");
  }
}

void MsdAccumulator::check_checkpoint_interval(const std::vector<double>& interval) const {
  if (interval.size() != 1 || interval[0] != options_.sample_interval) {
    throw std::invalid_argument("MSD checkpoint: sample interval differs from this run's");
  }
}

void MsdAccumulator::restore_checkpoint_counters(const std::vector<std::int64_t>& samples,
                                                 const std::vector<double>& first_time) {
  const std::size_t lags = lag_samples_.size();
  const std::size_t block_cells = block_start_.size() * lags;
  if (samples.size() != 2 || samples[1] < 0 || first_time.size() != 1 ||
      lag_count_.size() != lags || lag_sum_.size() != lags || block_count_.size() != block_cells ||
      block_sum_.size() != block_cells ||
      origin_dy_.size() !=
          static_cast<std::size_t>(std::min(samples[1], origin_capacity_)) * grain_count_) {
    throw std::invalid_argument("MSD checkpoint: array sizes inconsistent with the layout");
  }
  sample_count_ = samples[0];
  stored_origins_ = samples[1];
  first_time_ = first_time[0];
}

std::vector<std::int64_t> MsdAccumulator::log_spaced_lags(std::int64_t max_lag,
                                                          std::int64_t per_decade) {
  std::vector<std::int64_t> lags;
  if (max_lag < 1 || per_decade < 1) return lags;
  for (std::int64_t k = 0;; ++k) {
    const double lag = std::pow(10.0, static_cast<double>(k) / static_cast<double>(per_decade));
    if (lag > static_cast<double>(max_lag)) break;
    const std::int64_t rounded = std::llround(lag);
    if (rounded <= max_lag && (lags.empty() || rounded > lags.back())) lags.push_back(rounded);
  }
  if (lags.back() != max_lag) lags.push_back(max_lag);
  return lags;
}

void MsdAccumulator::direct_msd(std::span<const double> dy_by_sample, std::size_t grain_count,
                                std::span<const std::int64_t> lag_samples,
                                std::int64_t origin_stride, std::int64_t max_origins,
                                std::vector<double>& msd, std::vector<std::int64_t>& count) {
  msd.assign(lag_samples.size(), kNaN);
  count.assign(lag_samples.size(), 0);
  if (grain_count == 0 || origin_stride < 1) return;
  const auto samples = static_cast<std::int64_t>(dy_by_sample.size() / grain_count);
  const auto grains = static_cast<double>(grain_count);
  for (std::size_t k = 0; k < lag_samples.size(); ++k) {
    const std::int64_t lag = lag_samples[k];
    double sum = 0.0;
    for (std::int64_t slot = 0; slot < max_origins; ++slot) {
      const std::int64_t origin = slot * origin_stride;
      if (origin + lag >= samples) break;
      const double* start = dy_by_sample.data() + origin * grain_count;
      const double* end = dy_by_sample.data() + (origin + lag) * grain_count;
      double mean = 0.0;
      for (std::size_t i = 0; i < grain_count; ++i) mean += end[i] - start[i];
      mean /= grains;
      double squares = 0.0;
      for (std::size_t i = 0; i < grain_count; ++i) {
        const double displacement = end[i] - start[i] - mean;
        squares += displacement * displacement;
      }
      sum += squares / grains;
      ++count[k];
    }
    if (count[k] > 0) msd[k] = sum / static_cast<double>(count[k]);
  }
}

DiffusivityFit MsdAccumulator::fit_diffusivity(std::span<const double> time,
                                               std::span<const double> msd, double min_time,
                                               double max_time) {
  DiffusivityFit fit;
  const auto in_range = [&](std::size_t k) {
    return time[k] > min_time && time[k] <= max_time && std::isfinite(msd[k]);
  };
  double sum_t = 0.0, sum_m = 0.0;
  for (std::size_t k = 0; k < time.size(); ++k) {
    if (in_range(k)) {
      sum_t += time[k];
      sum_m += msd[k];
      ++fit.points;
    }
  }
  if (fit.points == 0) {
    fit.diffusivity = fit.intercept = fit.diffusivity_through_origin = kNaN;
    return fit;
  }
  const double mean_t = sum_t / static_cast<double>(fit.points);
  const double mean_m = sum_m / static_cast<double>(fit.points);
  double centred_tt = 0.0, centred_tm = 0.0, raw_tt = 0.0, raw_tm = 0.0;
  for (std::size_t k = 0; k < time.size(); ++k) {
    if (in_range(k)) {
      centred_tt += (time[k] - mean_t) * (time[k] - mean_t);
      centred_tm += (time[k] - mean_t) * (msd[k] - mean_m);
      raw_tt += time[k] * time[k];
      raw_tm += time[k] * msd[k];
    }
  }
  fit.diffusivity_through_origin = raw_tm / raw_tt / 2.0;
  if (fit.points >= 2 && centred_tt > 0.0) {
    const double slope = centred_tm / centred_tt;
    fit.diffusivity = slope / 2.0;
    fit.intercept = mean_m - slope * mean_t;
  } else {
    fit.diffusivity = fit.intercept = kNaN;
  }
  return fit;
}

MsdCrossover MsdAccumulator::find_crossover(std::span<const double> time,
                                            std::span<const double> msd, double slope) {
  MsdCrossover crossover{kNaN, kNaN};
  const std::size_t points = std::min(time.size(), msd.size());
  if (points < 3) return crossover;
  // Slope of segment k (between points k and k + 1), at log of its geometric-mean time.
  auto segment = [&](std::size_t k, double& log_mid, double& segment_slope) {
    log_mid = 0.5 * (std::log(time[k]) + std::log(time[k + 1]));
    segment_slope = (msd[k] > 0.0 && msd[k + 1] > 0.0 && time[k] > 0.0)
                        ? std::log(msd[k + 1] / msd[k]) / std::log(time[k + 1] / time[k])
                        : kNaN;
  };
  double log_mid = 0.0, current = 0.0;
  segment(0, log_mid, current);
  for (std::size_t k = 0; k + 2 < points; ++k) {
    double next_log_mid = 0.0, next = 0.0;
    segment(k + 1, next_log_mid, next);
    if (current >= slope && next < slope) {
      const double fraction = (current - slope) / (current - next);
      const double log_time = log_mid + fraction * (next_log_mid - log_mid);
      crossover.time = std::exp(log_time);
      // MSD between the two lags bracketing the crossover time (points k .. k + 2).
      const std::size_t left = log_time < std::log(time[k + 1]) ? k : k + 1;
      const double along =
          (log_time - std::log(time[left])) / (std::log(time[left + 1]) - std::log(time[left]));
      crossover.msd =
          std::exp(std::log(msd[left]) + along * (std::log(msd[left + 1]) - std::log(msd[left])));
      return crossover;
    }
    log_mid = next_log_mid;
    current = next;
  }
  return crossover;
}

}  // namespace shearcell
