#pragma once
// Transverse mean square displacement <dy^2>(tau) of the measured window, accumulated on the fly
// from the engine's samples, with the diffusivity fit, its block standard error and the
// super-diffusive -> diffusive crossover (Kharel & Rognon; docs/physics.md, "Diffusion").
//
// Conventions (units: d = 1, t_i = 1; times in t_i, MSD in d^2):
// - Samples arrive every dt_s; sample n is at first_time + n dt_s. The window holds M + 1 samples,
//   M = round(T / dt_s), so lags run from dt_s to T.
// - Lags: the distinct integers round(10^(k / lags_per_decade)) <= M, plus M itself.
// - Time origins: every s-th sample, s = ceil(M / max_origins), at most max_origins of them (200 by
//   default), all kept for the whole window because the longest lag spans it. Origins a strain of
//   T gamma_dot / 200 apart (0.125 for the default 25) are already closer than the strain over
//   which displacements decorrelate (the crossover strain d / l, at most ~1), so denser origins
//   would add cost rather than information.
//   Memory: max_origins * N doubles (23 MB at N = 14,600).
// - Each origin-lag pair contributes the mean over grains of (dy_i - <dy>)^2: the centre-of-mass
//   displacement <dy> of that pair is subtracted, so a drift of the whole packing adds nothing.
//   msd(lag) is the mean of these over the pairs that fit in the samples seen.
// - Grains are reduced in fixed chunks of 512 (mean, then squares about it), chunks merged in chunk
//   order: the result is bit-identical for any OpenMP thread count.
// - Fit: least squares msd = 2 D t + c, every lag weighted equally, over the lags with
//   t gamma_dot > fit_from and t <= T / blocks (the block length, see below). The intercept is free
//   because the super-diffusive start leaves the diffusive branch offset from the origin (c of
//   order -(crossover MSD)); forcing c = 0 would bias D unless the fit started far beyond the
//   crossover. The through-origin slope sum(t msd) / (2 sum t^2) over the same lags is reported
//   too. The upper limit keeps the fit where its block error is honest: lags near T average over a
//   handful of origins (the last over one), and on seeded random walks a fit up to T scattered 3.2
//   times more than the block SE claimed (rms z over 40 seeds); capped at T / blocks, rms z = 1.0.
//   The MSD itself is reported up to T.
// - Standard error: the window is cut into `blocks` (5) equal, disjoint time blocks
//   [floor(b M / B), floor((b + 1) M / B)] in samples; block b's own MSD uses only the origin-lag
//   pairs lying wholly inside it and is fitted over the same lag range. With D_b the block slopes,
//   SE = std(D_b, ddof = 1) / sqrt(B). NaN when a block has fewer than 2 lags in the fit range
//   (a window shorter than about blocks * fit_from / gamma_dot) or when blocks = 1.
// - Lengthened window (extend_window, a run continued past the window it was laid out with): the
//   lags, the origin stride s and the time blocks' width stay as laid out, so the curve's range
//   and the fit range (up to T / blocks of the laid-out T) do not move; origins keep being taken
//   every s samples up to the new end, M' = round(M factor), in a ring of the same capacity (an
//   origin is dropped once the longest lag has passed it, M <= capacity s), so memory stays the
//   same. The ring takes every s-th sample past the window's end too, without pairing it, so a
//   window lengthened after its end pairs the same origins as one lengthened before it (pairs
//   completed by samples past M before the lengthening are lost: a finished run takes none); time
//   blocks [floor(b M / B), floor((b + 1) M / B)] continue for every b that starts below M', and
//   those that end by M' (b < floor(M' B / M)) enter the error, so a window lengthened in two
//   steps has the blocks of one lengthened in one. More origins and blocks: the same estimator of
//   D, averaged over more of them.
// - Crossover: the log-log slope between consecutive lags, placed at their geometric mean time;
//   the first place where it falls from >= 1.5 to < 1.5, interpolated linearly in log t; the MSD
//   there is interpolated linearly in log-log between the bracketing lags. NaN when never crossed.
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace shearcell {

struct MsdOptions {
  double sample_interval = 0.0;    ///< dt_s, time between samples, in t_i
  double window_length = 0.0;      ///< T = measure_strain / gamma_dot, in t_i
  double shear_rate = 0.0;         ///< gamma_dot, in 1/t_i (fit range and crossover units)
  double fit_from = 2.0;           ///< lags with t gamma_dot above this enter the fit
  std::int64_t max_origins = 200;  ///< bound on stored time origins
  std::int64_t lags_per_decade = 10;
  std::int64_t blocks = 5;  ///< independent time blocks for the standard error
};

/// A straight-line fit msd = 2 D t + c, and the through-origin variant msd = 2 D0 t.
struct DiffusivityFit {
  double diffusivity = 0.0;                 ///< D, in d^2 / t_i
  double intercept = 0.0;                   ///< c, in d^2
  double diffusivity_through_origin = 0.0;  ///< D0, in d^2 / t_i
  std::int64_t points = 0;                  ///< lags fitted; D is NaN when fewer than 2
};

/// Where the log-log slope of the MSD falls through a threshold (1.5 by default).
struct MsdCrossover {
  double time = 0.0;  ///< in t_i; NaN when the slope never falls through
  double msd = 0.0;   ///< in d^2
};

struct MsdResult {
  std::vector<double> lag_time;     ///< in t_i; only lags with at least one origin-lag pair
  std::vector<double> msd;          ///< <dy^2>, centre-of-mass displacement removed, in d^2
  std::vector<std::int64_t> count;  ///< origin-lag pairs averaged per lag (each over all grains)
  double diffusivity = 0.0;         ///< D from the free-intercept fit, in d^2 / t_i
  double diffusivity_err = 0.0;     ///< block standard error of D
  double intercept = 0.0;           ///< c, in d^2
  double diffusivity_through_origin = 0.0;  ///< D0 of msd = 2 D0 t over the same lags
  std::int64_t fit_points = 0;
  double fit_from_time = 0.0;  ///< fit range: fit_from_time < t <= fit_until_time, in t_i
  double fit_until_time = 0.0;
  std::vector<double> block_diffusivity;  ///< D_b of each time block (NaN if it cannot be fitted)
  double crossover_strain = 0.0;          ///< t_c gamma_dot, the crossover time in 1/gamma_dot
  double crossover_msd = 0.0;             ///< MSD at the crossover, in d^2
};

class MsdAccumulator {
 public:
  /// Throws std::invalid_argument for a non-positive interval, shear rate or origin bound, or a
  /// window shorter than one interval.
  MsdAccumulator(std::size_t grain_count, const MsdOptions& options);

  /// One sample: grain i's accumulated y displacement is dy_unwrapped_by_id[i]. `time` must be
  /// first_time + n dt_s (to 1 % of dt_s) for the n-th call, else std::invalid_argument. Samples
  /// past the window are accepted; they only complete pairs of the stored origins at the tabulated
  /// lags.
  void add_sample(double time, std::span<const double> dy_unwrapped_by_id);

  std::int64_t sample_count() const { return sample_count_; }
  std::size_t grain_count() const { return grain_count_; }
  /// The tabulated lags, in samples (multiples of dt_s), ascending.
  std::span<const std::int64_t> lag_samples() const { return lag_samples_; }
  /// Samples between stored origins.
  std::int64_t origin_stride() const { return origin_stride_; }
  const MsdOptions& options() const { return options_; }

  /// Lengthens the window to `factor` (>= 1) times the laid-out one (see the header comment);
  /// before or after samples arrive, and again for a longer one. std::invalid_argument below 1.
  void extend_window(double factor);
  /// The window's length in samples after extend_window (M when not lengthened).
  std::int64_t extended_samples() const { return extended_samples_; }

  /// The curve, fit, block error and crossover from the samples so far.
  MsdResult result() const;

  /// Checkpoint: names every member that future results depend on, under keys prefix + name,
  /// through `archive` (a SavingArchive or LoadingArchive of src/engine/state_archive.h: any class
  /// with their `reals`, `integers` and `kLoading`). Loading expects an accumulator built with the
  /// same grain count and options and throws std::invalid_argument when the checkpoint's layout or
  /// array sizes differ from its own; the archive reports missing keys. After a failed load the
  /// accumulator is to be discarded.
  template <class Archive>
  void visit(Archive& archive, const std::string& prefix) {
    std::vector<std::int64_t> layout = checkpoint_layout();
    archive.integers(prefix + "layout", layout);
    if constexpr (Archive::kLoading) check_checkpoint_layout(layout);
    std::vector<double> interval = {options_.sample_interval};
    archive.reals(prefix + "sample_interval", interval);
    if constexpr (Archive::kLoading) check_checkpoint_interval(interval);
    std::vector<std::int64_t> samples = {sample_count_, stored_origins_};
    std::vector<double> first_time = {first_time_};
    archive.integers(prefix + "samples", samples);
    archive.integers(prefix + "lag_count", lag_count_);
    archive.integers(prefix + "block_count", block_count_);
    archive.reals(prefix + "first_time", first_time);
    archive.reals(prefix + "lag_sum", lag_sum_);
    archive.reals(prefix + "block_sum", block_sum_);
    archive.reals(prefix + "origin_dy", origin_dy_);  // keeps its reservation when it fits
    if constexpr (Archive::kLoading) restore_checkpoint_counters(samples, first_time);
  }

  // Offline helpers.

  /// Distinct round(10^(k / per_decade)) up to max_lag, then max_lag itself.
  static std::vector<std::int64_t> log_spaced_lags(std::int64_t max_lag, std::int64_t per_decade);

  /// Direct O(samples^2 N) reference: displacement samples stored sample-major
  /// (dy_by_sample[n * grain_count + i]); origins every origin_stride samples, at most max_origins
  /// of them; the same centre-of-mass convention. msd[k] is NaN and count[k] 0 when no pair fits.
  static void direct_msd(std::span<const double> dy_by_sample, std::size_t grain_count,
                         std::span<const std::int64_t> lag_samples, std::int64_t origin_stride,
                         std::int64_t max_origins, std::vector<double>& msd,
                         std::vector<std::int64_t>& count);

  /// Least-squares msd = 2 D t + c over the points with min_time < time <= max_time (and the
  /// through-origin D0 over the same points).
  static DiffusivityFit fit_diffusivity(std::span<const double> time, std::span<const double> msd,
                                        double min_time,
                                        double max_time = std::numeric_limits<double>::infinity());

  /// First fall of the log-log slope through `slope` (see the header comment). Times in t_i.
  static MsdCrossover find_crossover(std::span<const double> time, std::span<const double> msd,
                                     double slope = 1.5);

 private:
  void process_pairs(std::span<const double> dy);
  /// Grain count, M, s, origin capacity, lags, blocks: what the stored arrays' layout rests on.
  std::vector<std::int64_t> checkpoint_layout() const;
  void check_checkpoint_layout(const std::vector<std::int64_t>& layout) const;
  void check_checkpoint_interval(const std::vector<double>& interval) const;
  /// Checks the loaded arrays' sizes against the layout, then sets the sample counters.
  void restore_checkpoint_counters(const std::vector<std::int64_t>& samples,
                                   const std::vector<double>& first_time);

  std::size_t grain_count_;
  MsdOptions options_;
  std::int64_t window_samples_;    ///< M: the longest lag, in samples
  std::int64_t origin_stride_;     ///< s
  std::int64_t origin_capacity_;   ///< origin slots (a ring once origins outnumber them)
  std::int64_t extended_samples_;  ///< M': the window's end in samples (M unless lengthened)
  std::int64_t origin_limit_;      ///< origins that pair: those below M'
  std::vector<std::int64_t> lag_samples_;
  std::vector<std::int64_t> block_start_, block_end_;  ///< sample bounds of each time block
  std::int64_t block_samples_;  ///< the shortest block, in samples: the longest fitted lag

  // State (checkpointed).
  std::int64_t sample_count_ = 0;
  double first_time_ = 0.0;
  std::int64_t stored_origins_ = 0;
  /// Origin k in slot k % capacity holds dy at sample k s, grain-contiguous.
  std::vector<double> origin_dy_;
  std::vector<double> lag_sum_;  ///< per lag: sum over pairs of the pair's grain-mean square
  std::vector<std::int64_t> lag_count_;
  std::vector<double> block_sum_;  ///< [block * lags + lag]
  std::vector<std::int64_t> block_count_;

  // Scratch reused every sample.
  std::vector<std::int64_t> pair_lag_, pair_origin_;
  std::vector<double> chunk_partial_;  ///< [(chunk * pairs + pair) * 2 + {sum, squares}]
};

}  // namespace shearcell
