#include "src/analysis/pair_correlation.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "src/core/block_error.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shearcell {
namespace pair_correlation_detail {
struct Binning {
  double cutoff_squared;  ///< pairs count when r2 < this
  double bin_width;
  double inverse_width;
  std::int32_t last_bin;
  std::int32_t outside;  ///< histogram slot of the pairs not counted
};
}  // namespace pair_correlation_detail

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Pairs whose bin indices are computed in one vectorised pass before the histogram pass; small
// enough for the index buffer to stay in L1.
constexpr std::size_t kTile = 256;
// Interleaved histogram copies: consecutive pairs of a spatially sorted packing often share a
// bin, and a single copy would serialise on the store-to-load latency of that counter.
constexpr std::size_t kCopies = 4;
// Bits of a double whose halved exponent approximates 1/sqrt (the classic reciprocal square root
// estimate for binary64, constant of Lomont / Robertson; relative error below 3.5 %).
constexpr std::int64_t kReciprocalSqrtMagic = 0x5FE6EB50C7B537A9;

// Bin b of a squared distance: (b w)^2 <= r2 < ((b + 1) w)^2, evaluated in double arithmetic.
// r comes from the reciprocal square root estimate refined by three Newton steps (relative error
// ~1e-10, multiplies only) rather than std::sqrt, whose errno semantics (GCC's default
// -fmath-errno) keep the pair loop scalar; the estimate can land one bin off next to an edge, and
// the two exact comparisons put it right.
inline std::int32_t bin_of_squared_distance(double r2, double bin_width, double inverse_width) {
  const double r2_floor = std::max(r2, 1e-200);  // keeps the estimate finite at r2 = 0
  double inverse_r =
      std::bit_cast<double>(kReciprocalSqrtMagic - (std::bit_cast<std::int64_t>(r2_floor) >> 1));
  inverse_r *= 1.5 - 0.5 * r2_floor * inverse_r * inverse_r;
  inverse_r *= 1.5 - 0.5 * r2_floor * inverse_r * inverse_r;
  inverse_r *= 1.5 - 0.5 * r2_floor * inverse_r * inverse_r;
  std::int32_t bin = static_cast<std::int32_t>(r2 * inverse_r * inverse_width);
  const double lower = bin * bin_width;
  const double upper = (bin + 1) * bin_width;
  bin = r2 >= upper * upper ? bin + 1 : bin;
  bin = r2 < lower * lower ? bin - 1 : bin;
  return bin;
}

using pair_correlation_detail::Binning;

// Pairs of grain (xi, yi) with the `count` <= kTile grains at xj, yj: histogram slot b (the bin),
// or `outside`. Slots of kCopies interleaved copies, `stride` apart.
void count_tile(const LeesEdwardsBox& box, double xi, double yi, const double* __restrict xj,
                const double* __restrict yj, std::size_t count, const Binning& binning,
                std::int64_t* histogram, std::size_t stride, std::int32_t* __restrict slot) {
  // Local copies: provably unaliased by the index stores, so they stay in registers and the pair
  // loop vectorises.
  const LeesEdwardsBox cell = box;
  count = std::min(count, kTile);  // the slot buffer's length
  const double cutoff_squared = binning.cutoff_squared;
  const double bin_width = binning.bin_width;
  const double inverse_width = binning.inverse_width;
  const std::int32_t last_bin = binning.last_bin;
  const std::int32_t outside = binning.outside;
  for (std::size_t j = 0; j < count; ++j) {
    const PairSeparation s = separation(cell, xi, yi, xj[j], yj[j]);
    const double r2 = s.dx * s.dx + s.dy * s.dy;
    const std::int32_t bin =
        std::min(bin_of_squared_distance(r2, bin_width, inverse_width), last_bin);
    slot[j] = r2 < cutoff_squared ? bin : outside;
  }
  std::size_t j = 0;
  for (; j + kCopies <= count; j += kCopies) {
    for (std::size_t copy = 0; copy < kCopies; ++copy) ++histogram[copy * stride + slot[j + copy]];
  }
  for (; j < count; ++j) ++histogram[slot[j]];
}

// Pairs (i, j) for j in (i, n).
void count_row(const LeesEdwardsBox& box, const double* x, const double* y, std::size_t i,
               std::size_t n, const Binning& binning, std::int64_t* histogram, std::size_t stride,
               std::int32_t* index) {
  for (std::size_t tile_begin = i + 1; tile_begin < n; tile_begin += kTile) {
    count_tile(box, x[i], y[i], x + tile_begin, y + tile_begin, std::min(kTile, n - tile_begin),
               binning, histogram, stride, index);
  }
}

}  // namespace

std::int64_t reference_interval(std::int64_t grains, std::int64_t snapshots, double pair_budget) {
  const double pairs = 0.5 * static_cast<double>(grains) * static_cast<double>(grains - 1);
  if (snapshots <= 1 || !(pairs > 0.0)) return 1;
  const double affordable = std::floor(pair_budget / pairs);
  const auto references =
      static_cast<std::int64_t>(std::clamp(affordable, 1.0, static_cast<double>(snapshots)));
  return (snapshots + references - 1) / references;  // ceil: at most `references` of them
}

PairCorrelationAccumulator::PairCorrelationAccumulator(const PairCorrelationOptions& options)
    : options_(options) {
  if (options.far_pairs == FarPairs::Counted && options.near_every != 1)
    throw std::invalid_argument("g(r): counted far bins count the near bins in every snapshot");
  if (!(options.bin_width > 0.0) || !(options.r_max > 0.0) || options.blocks < 1 ||
      options.expected_snapshots < 1 || options.reference_every < 1 || options.near_every < 1) {
    throw std::invalid_argument(
        "g(r): r_max, bin_width, blocks, expected_snapshots, reference_every and near_every must "
        "be > 0");
  }
  // A hair of tolerance so that r_max = 60 with w = 0.1 gives 600 bins despite 60 / 0.1 rounding.
  const double bins = std::floor(options.r_max / options.bin_width + 1e-9);
  // The bin estimate is refined to ~1e-10 relative, far inside one bin for up to 1e7 bins.
  if (!(bins >= 1.0) || bins > 1e7) {
    throw std::invalid_argument("g(r): r_max / bin_width must give between 1 and 1e7 bins");
  }
  bins_ = static_cast<std::int32_t>(bins);
  near_bins_ = static_cast<std::int32_t>(std::clamp(
      std::floor(std::max(0.0, options.exact_within) / options.bin_width + 1e-9), 0.0, bins));
  const auto blocks = static_cast<std::size_t>(options.blocks);
  block_snapshots_.assign(blocks, 0);
  block_all_.assign(blocks * bins_, 0);
  block_same_.assign(blocks * bins_, 0);
  block_self_all_.assign(blocks, 0);
  block_self_same_.assign(blocks, 0);
  block_reference_snapshots_.assign(blocks, 0);
  block_near_snapshots_.assign(blocks, 0);
  block_homogeneous_.assign(blocks * bins_, 0.0);
}

void PairCorrelationAccumulator::add_snapshot(std::span<const double> x, std::span<const double> y,
                                              const LeesEdwardsBox& box,
                                              const VortexSets& vortices) {
  const std::size_t n = x.size();
  if (y.size() != n) throw std::invalid_argument("g(r): x and y differ in length");
  const auto grains = static_cast<std::int32_t>(n);

  // Each grain's vortices (ascending labels) as compressed rows; its primary label is the first.
  grain_vortex_offsets_.assign(n + 1, 0);
  const std::size_t vortex_count = vortices.count();
  for (std::size_t v = 0; v < vortex_count; ++v) {
    if (vortices.offsets[v] < 0 || vortices.offsets[v + 1] < vortices.offsets[v] ||
        static_cast<std::size_t>(vortices.offsets[v + 1]) > vortices.grains.size()) {
      throw std::invalid_argument("g(r): vortex offsets are not a valid compressed-row index");
    }
    for (const std::int32_t grain : vortices.vortex(v)) {
      if (grain < 0 || grain >= grains) {
        throw std::invalid_argument("g(r): vortex " + std::to_string(v) + " holds grain " +
                                    std::to_string(grain) + " of " + std::to_string(n));
      }
      ++grain_vortex_offsets_[grain + 1];
    }
  }
  std::partial_sum(grain_vortex_offsets_.begin(), grain_vortex_offsets_.end(),
                   grain_vortex_offsets_.begin());
  // Memberships vary from snapshot to snapshot; reserving three per grain (most grains are in at
  // most one vortex) keeps later snapshots from reallocating.
  grain_vortices_.reserve(std::max<std::size_t>(3 * n, grain_vortex_offsets_[n]));
  grain_vortices_.resize(grain_vortex_offsets_[n]);
  stamp_.assign(grain_vortex_offsets_.begin(), grain_vortex_offsets_.end() - 1);  // fill cursor
  for (std::size_t v = 0; v < vortex_count; ++v) {
    for (const std::int32_t grain : vortices.vortex(v)) {
      grain_vortices_[stamp_[grain]++] = static_cast<std::int32_t>(v);
    }
  }
  std::int64_t grains_in_vortices = 0;
  for (std::size_t g = 0; g < n; ++g) {
    grains_in_vortices += grain_vortex_offsets_[g + 1] > grain_vortex_offsets_[g] ? 1 : 0;
  }

  Binning binning;
  binning.bin_width = options_.bin_width;
  binning.inverse_width = 1.0 / options_.bin_width;
  binning.last_bin = bins_ - 1;
  binning.outside = bins_;
  // The last edge written as the bin edges are, so that r2 < cutoff puts every pair in a bin.
  const double last_edge = bins_ * options_.bin_width;
  const double half_side = 0.5 * std::min(box.length, box.height);
  binning.cutoff_squared = half_side < last_edge ? half_side * half_side : last_edge * last_edge;

  const auto block = static_cast<std::size_t>(std::min<std::int64_t>(
      block_count() - 1, snapshots_ * options_.blocks / options_.expected_snapshots));
  std::int64_t* block_all = block_all_.data() + block * bins_;
  std::int64_t* block_same = block_same_.data() + block * bins_;

  if (options_.far_pairs == FarPairs::Homogeneous) {
    add_homogeneous_far_bins(n, box, binning, block);
    if (near_bins_ > 0 && snapshots_ % options_.near_every == 0) {
      count_near_bins(x, y, box, binning, block_all);
      ++block_near_snapshots_[block];
    }
  } else if (near_bins_ > 0 && snapshots_ % options_.reference_every != 0 &&
             near_pairs_.build(x, y, box, near_bins_ * binning.bin_width)) {
    count_near_bins_from_cells(box, binning, block_all);
    ++block_near_snapshots_[block];
  } else {
    count_all_bins(x, y, box, binning, block_all, bins_);
    ++block_reference_snapshots_[block];
    ++block_near_snapshots_[block];
  }

  // Same-vortex pairs, over the pairs within each vortex only. A pair held by several vortices
  // counts once, in the first (lowest label) of them: vortex v counts (a, b) unless both grains
  // are in several vortices and their first common one comes before v.
  const std::int32_t* offsets = grain_vortex_offsets_.data();
  const std::int32_t* memberships = grain_vortices_.data();
  auto first_common_vortex = [&](std::int32_t a, std::int32_t b) {
    std::int32_t p = offsets[a], q = offsets[b];
    while (p < offsets[a + 1] && q < offsets[b + 1]) {
      if (memberships[p] == memberships[q]) return memberships[p];
      if (memberships[p] < memberships[q]) {
        ++p;
      } else {
        ++q;
      }
    }
    return std::int32_t{-1};
  };
  for (std::size_t v = 0; v < vortex_count; ++v) {
    const std::span<const std::int32_t> members = vortices.vortex(v);
    for (std::size_t p = 0; p < members.size(); ++p) {
      const std::int32_t a = members[p];
      const bool a_in_several = offsets[a + 1] - offsets[a] >= 2;
      for (std::size_t q = p + 1; q < members.size(); ++q) {
        const std::int32_t b = members[q];
        if (a_in_several && offsets[b + 1] - offsets[b] >= 2 &&
            first_common_vortex(a, b) != static_cast<std::int32_t>(v)) {
          continue;
        }
        const PairSeparation s = separation(box, x[a], y[a], x[b], y[b]);
        const double r2 = s.dx * s.dx + s.dy * s.dy;
        if (!(r2 < binning.cutoff_squared)) continue;
        ++block_same[std::min(bin_of_squared_distance(r2, binning.bin_width, binning.inverse_width),
                              binning.last_bin)];
      }
    }
  }

  if (options_.self_pairs) {
    block_self_all_[block] += static_cast<std::int64_t>(n);
    block_self_same_[block] += grains_in_vortices;
  }
  ++block_snapshots_[block];
  ++snapshots_;
}

void PairCorrelationAccumulator::add_homogeneous_far_bins(std::size_t n, const LeesEdwardsBox& box,
                                                          const Binning& binning,
                                                          std::size_t block) {
  // N (N - 1) / 2 pairs spread evenly over the L x H rectangle of minimum-image separations; the
  // bin holding the cutoff gets the part of its annulus below it.
  const double pairs = 0.5 * static_cast<double>(n) * (static_cast<double>(n) - 1.0);
  const double density = pairs / (box.length * box.height);
  double* far = block_homogeneous_.data() + block * bins_;
  for (std::int32_t b = near_bins_; b < bins_; ++b) {
    const double lower = b * binning.bin_width;
    if (!(lower * lower < binning.cutoff_squared)) break;
    const double upper = (b + 1) * binning.bin_width;
    const double upper_squared = std::min(upper * upper, binning.cutoff_squared);
    far[b] += density * std::numbers::pi * (upper_squared - lower * lower);
  }
}

PairCorrelationAccumulator::Binning PairCorrelationAccumulator::near_binning(
    const Binning& binning) const {
  Binning near = binning;
  const double near_edge = near_bins_ * options_.bin_width;
  near.cutoff_squared = std::min(binning.cutoff_squared, near_edge * near_edge);
  near.last_bin = near_bins_ - 1;
  near.outside = near_bins_;
  return near;
}

void PairCorrelationAccumulator::count_near_bins(std::span<const double> x,
                                                 std::span<const double> y,
                                                 const LeesEdwardsBox& box, const Binning& binning,
                                                 std::int64_t* block_all) {
  if (near_pairs_.build(x, y, box, near_bins_ * binning.bin_width)) {
    count_near_bins_from_cells(box, binning, block_all);
    return;
  }
  // A cell too small for the cell list: the whole triangle, of which the near bins are kept.
  const Binning near = near_binning(binning);
  count_all_bins(x, y, box, near, block_all, near_bins_);
}

int PairCorrelationAccumulator::team_size() {
#ifdef _OPENMP
  return std::max(1, omp_get_max_threads());
#else
  return 1;
#endif
}

std::size_t PairCorrelationAccumulator::zero_thread_histograms(int threads, std::int32_t bins) {
  // Padded to a cache line, so that threads never write into one another's line; zeroed here, not
  // by each thread: a team may run with fewer threads (an `if` clause) and the merge reads every
  // slot. One slot past the bins takes the pairs outside them.
  const std::size_t stride = (static_cast<std::size_t>(bins + 1) + 7) / 8 * 8;
  thread_histograms_.assign(static_cast<std::size_t>(threads) * kCopies * stride, 0);
  return stride;
}

std::int64_t* PairCorrelationAccumulator::own_histograms(std::size_t stride) {
  int thread = 0;
#ifdef _OPENMP
  thread = omp_get_thread_num();
#endif
  return thread_histograms_.data() + static_cast<std::size_t>(thread) * kCopies * stride;
}

void PairCorrelationAccumulator::merge_thread_histograms(int threads, std::size_t stride,
                                                         std::int32_t bins,
                                                         std::int64_t* block_all) const {
  for (int thread = 0; thread < threads; ++thread) {
    for (std::size_t copy = 0; copy < kCopies; ++copy) {
      const std::int64_t* histogram =
          thread_histograms_.data() + (thread * kCopies + copy) * stride;
      for (std::int32_t b = 0; b < bins; ++b) block_all[b] += histogram[b];
    }
  }
}

void PairCorrelationAccumulator::count_near_bins_from_cells(const LeesEdwardsBox& box,
                                                            const Binning& binning,
                                                            std::int64_t* block_all) {
  const Binning near = near_binning(binning);
  const std::size_t n = near_pairs_.size();
  const int threads = team_size();
  const std::size_t stride = zero_thread_histograms(threads, near_bins_);
  // Chunks of consecutive grains in cell order: each thread's partners stay in its cache, and the
  // integer counts do not depend on how the chunks are shared.
  constexpr std::size_t kChunk = 256;
  const auto chunks = static_cast<std::int64_t>((n + kChunk - 1) / kChunk);
#pragma omp parallel num_threads(threads) if (n >= 2048)
  {
    std::int64_t* histogram = own_histograms(stride);
    alignas(64) std::int32_t index[kTile];
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t chunk = 0; chunk < chunks; ++chunk) {
      const auto begin = static_cast<std::size_t>(chunk) * kChunk;
      near_pairs_.count(
          begin, std::min(n, begin + kChunk), box,
          [&](double xi, double yi, const double* xj, const double* yj, std::size_t count) {
            count_tile(box, xi, yi, xj, yj, count, near, histogram, stride, index);
          });
    }
  }
  merge_thread_histograms(threads, stride, near_bins_, block_all);
}

void PairCorrelationAccumulator::count_all_bins(std::span<const double> x,
                                                std::span<const double> y,
                                                const LeesEdwardsBox& box, const Binning& binning,
                                                std::int64_t* block_all, std::int32_t bins) {
  const std::size_t n = x.size();
  const int threads = team_size();
  const std::size_t stride = zero_thread_histograms(threads, bins);
  const double* xs = x.data();
  const double* ys = y.data();
  // A few hundred grains are done faster than a thread team wakes up.
#pragma omp parallel num_threads(threads) if (n >= 512)
  {
    std::int64_t* histogram = own_histograms(stride);
    alignas(64) std::int32_t index[kTile];
    // Row i holds n - 1 - i pairs: dynamic scheduling evens out the triangle.
#pragma omp for schedule(dynamic, 16)
    for (std::size_t i = 0; i < n; ++i) {
      count_row(box, xs, ys, i, n, binning, histogram, stride, index);
    }
  }
  merge_thread_histograms(threads, stride, bins, block_all);
}

void PairCorrelationAccumulator::summarise(std::size_t first, std::size_t last,
                                           std::vector<double>& all,
                                           std::vector<std::int64_t>& same, std::int64_t& self_all,
                                           std::int64_t& self_same) const {
  same.assign(bins_, 0);
  self_all = 0;
  self_same = 0;
  std::int64_t snapshots = 0;
  for (std::size_t block = first; block < last; ++block) {
    for (std::int32_t b = 0; b < bins_; ++b) same[b] += block_same_[block * bins_ + b];
    self_all += block_self_all_[block];
    self_same += block_self_same_[block];
    snapshots += block_snapshots_[block];
  }
  // Near bins: the range's own counts when every snapshot counted them, else the window's counts
  // per counting snapshot times the range's snapshots. Beyond: the range's homogeneous counts, or
  // the window's pairs per reference snapshot times the range's snapshots (exact integers when
  // every snapshot is a reference: a S / S).
  std::int64_t references = 0, near_snapshots = 0;
  std::vector<std::int64_t> counted(bins_, 0);
  for (std::size_t block = 0; block < block_snapshots_.size(); ++block) {
    for (std::int32_t b = 0; b < bins_; ++b) counted[b] += block_all_[block * bins_ + b];
    references += block_reference_snapshots_[block];
    near_snapshots += block_near_snapshots_[block];
  }
  all.assign(bins_, 0.0);
  if (options_.near_every == 1) {
    for (std::int32_t b = 0; b < near_bins_; ++b) {
      for (std::size_t block = first; block < last; ++block)
        all[b] += static_cast<double>(block_all_[block * bins_ + b]);
    }
  } else if (near_snapshots > 0) {
    for (std::int32_t b = 0; b < near_bins_; ++b) {
      all[b] = static_cast<double>(counted[b]) * static_cast<double>(snapshots) /
               static_cast<double>(near_snapshots);
    }
  }
  if (options_.far_pairs == FarPairs::Homogeneous) {
    for (std::int32_t b = near_bins_; b < bins_; ++b) {
      for (std::size_t block = first; block < last; ++block)
        all[b] += block_homogeneous_[block * bins_ + b];
    }
    return;
  }
  if (references == 0) return;
  for (std::int32_t b = near_bins_; b < bins_; ++b) {
    all[b] = static_cast<double>(counted[b]) * static_cast<double>(snapshots) /
             static_cast<double>(references);
  }
}

double PairCorrelationAccumulator::size_of(const std::vector<double>& all,
                                           const std::vector<std::int64_t>& same,
                                           std::int64_t self_all, std::int64_t self_same) const {
  auto weight = [&](double a, std::int64_t s) {
    if (options_.weight == PairWeight::Count) return static_cast<double>(s);
    return a > 0.0 ? static_cast<double>(s) / a : 0.0;
  };
  // The centres are stored before use, so no fused multiply-add joins them to the sums: l is
  // the same bits on every path that computes it.
  std::vector<double> centre(bins_), w(bins_);
  for (std::int32_t b = 0; b < bins_; ++b) {
    centre[b] = (b + 0.5) * options_.bin_width;
    w[b] = weight(all[b], same[b]);
  }
  const double self_w = weight(static_cast<double>(self_all), self_same);
  if (options_.distance == PairDistance::Centres) return vortex_size(centre, w, self_w);
  // Contact: r = rho - d, so l averages the centre distance rho itself (0 for the self bin).
  double weighted = 0.0, total = self_w;
  for (std::int32_t b = 0; b < bins_; ++b) {
    weighted += centre[b] * w[b];
    total += w[b];
  }
  return total > 0.0 ? weighted / total : kNaN;
}

PairCorrelationResult PairCorrelationAccumulator::result() const {
  PairCorrelationResult out;
  out.snapshots = snapshots_;
  std::vector<double> all;
  summarise(0, block_snapshots_.size(), all, out.same_pairs, out.self_all, out.self_same);
  out.all_pairs.assign(bins_, 0);
  for (std::size_t block = 0; block < block_snapshots_.size(); ++block) {
    for (std::int32_t b = 0; b < bins_; ++b) out.all_pairs[b] += block_all_[block * bins_ + b];
    out.reference_snapshots += block_reference_snapshots_[block];
  }
  out.bin_centre.resize(bins_);
  out.g.resize(bins_);
  for (std::int32_t b = 0; b < bins_; ++b) {
    out.bin_centre[b] = (b + 0.5) * options_.bin_width;
    out.g[b] = all[b] > 0.0 ? static_cast<double>(out.same_pairs[b]) / all[b] : 0.0;
  }
  out.all_pairs_per_window = all;
  out.self_g = out.self_all > 0
                   ? static_cast<double>(out.self_same) / static_cast<double>(out.self_all)
                   : 0.0;
  out.vortex_size = size_of(all, out.same_pairs, out.self_all, out.self_same);

  std::vector<std::int64_t> same;
  std::int64_t self_all = 0, self_same = 0;
  for (std::size_t block = 0; block < block_snapshots_.size(); ++block) {
    double block_size = kNaN;
    if (block_snapshots_[block] > 0) {
      summarise(block, block + 1, all, same, self_all, self_same);
      block_size = size_of(all, same, self_all, self_same);
    }
    out.block_vortex_size.push_back(block_size);
  }
  // Over the blocks with a size; NaN below two.
  out.vortex_size_err = finite_block_spread(out.block_vortex_size).standard_error_split_root();
  return out;
}

double PairCorrelationAccumulator::vortex_size(std::span<const double> bin_centre,
                                               std::span<const double> g, double self_g) {
  constexpr double kDiameter = 1.0;  // the mean diameter: the unit of length
  double weighted = kDiameter * self_g;
  double total = self_g;
  for (std::size_t b = 0; b < std::min(bin_centre.size(), g.size()); ++b) {
    weighted += (bin_centre[b] + kDiameter) * g[b];
    total += g[b];
  }
  return total > 0.0 ? weighted / total : kNaN;
}

std::vector<std::int64_t> PairCorrelationAccumulator::checkpoint_layout() const {
  std::vector<std::int64_t> layout = {bins_,
                                      options_.blocks,
                                      options_.expected_snapshots,
                                      options_.self_pairs ? 1 : 0,
                                      options_.reference_every,
                                      near_bins_};
  // Counted far bins with the near bins in every snapshot need nothing more: their checkpoints
  // keep the six-entry layout and its arrays.
  if (options_.far_pairs != FarPairs::Counted || options_.near_every != 1) {
    layout.push_back(options_.far_pairs == FarPairs::Homogeneous ? 1 : 0);
    layout.push_back(options_.near_every);
  }
  if (block_count() != options_.blocks) layout.push_back(block_count());
  return layout;
}

void PairCorrelationAccumulator::check_checkpoint_layout(
    const std::vector<std::int64_t>& layout, const std::vector<double>& bin_width) const {
  std::vector<std::int64_t> expected = checkpoint_layout();
  if (layout.size() == kEverySnapshotLayoutSize) expected.resize(kEverySnapshotLayoutSize);
  if (layout != expected || bin_width.size() != 1 || bin_width[0] != options_.bin_width) {
    throw std::invalid_argument(
        "g(r) checkpoint: bins, blocks, snapshots, self_pairs, the reference interval, far pairs "
        "or the near interval differ from this run's");
  }
}

void PairCorrelationAccumulator::extend_blocks(std::int64_t blocks) {
  if (blocks <= block_count()) return;
  const auto b = static_cast<std::size_t>(blocks);
  block_snapshots_.resize(b, 0);
  block_all_.resize(b * static_cast<std::size_t>(bins_), 0);
  block_same_.resize(b * static_cast<std::size_t>(bins_), 0);
  block_self_all_.resize(b, 0);
  block_self_same_.resize(b, 0);
  block_reference_snapshots_.resize(b, 0);
  block_near_snapshots_.resize(b, 0);
  block_homogeneous_.resize(b * static_cast<std::size_t>(bins_), 0.0);
}

void PairCorrelationAccumulator::restore_checkpoint_counters(
    const std::vector<std::int64_t>& snapshots) {
  const auto blocks = static_cast<std::size_t>(block_count());
  const std::size_t block_bins = blocks * static_cast<std::size_t>(bins_);
  if (snapshots.size() != 1 || block_snapshots_.size() != blocks ||
      block_all_.size() != block_bins || block_same_.size() != block_bins ||
      block_self_all_.size() != blocks || block_self_same_.size() != blocks ||
      block_reference_snapshots_.size() != blocks || block_near_snapshots_.size() != blocks ||
      block_homogeneous_.size() != block_bins) {
    throw std::invalid_argument("g(r) checkpoint: array sizes inconsistent with the layout");
  }
  snapshots_ = snapshots[0];
}

}  // namespace shearcell
