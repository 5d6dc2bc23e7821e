#pragma once
// g(r): the probability that two grains a distance r apart belong to the same vortex, and the mean
// vortex size l = sum_r (r + d) g(r) / sum_r g(r) (Kharel & Rognon), accumulated over snapshots
// with exact integer pair counts.
//
// Conventions (units: d = 1):
// - Distances are minimum-image, from the Lees–Edwards `separation`. Each unordered pair of
//   distinct grains counts once. Bin b (b = 0 .. bins-1, bins = floor(r_max / bin_width)) holds the
//   pairs with (b w)^2 <= r^2 < ((b + 1) w)^2, evaluated in double arithmetic on r^2 = dx^2 + dy^2;
//   its centre is (b + 1/2) w. Pairs beyond the last bin, or at r >= half the smaller cell side of
//   that snapshot (where the minimum image stops being unique), are not counted.
// - "Same vortex": some vortex holds both grains (vortices touching at a grain share it).
// - Self pairs (option, default on): a separate r = 0 bin counts each grain with itself, all = 1
//   per grain, same = 1 if the grain is in a vortex; it enters l with r = 0, i.e. weight (0 + d).
// - Same-vortex pairs are counted in every snapshot, over the pairs within each vortex (O(sum of
//   vortex sizes squared)). The all-pairs counts near contact, closer than `exact_within` (rounded
//   down to a bin edge), where the packing's structure is, come from a cell list (O(N)) in every
//   `near_every`-th snapshot (the first, then every k-th); with k = 1 a range's near bins are its
//   own counts, otherwise the window's near counts times S_range / R_near.
// - The bins beyond (FarPairs::Homogeneous, the default) hold the homogeneous count of each
//   snapshot's own cell: N (N - 1) / 2 pairs spread evenly over the minimum-image rectangle
//   L x H, so a bin [r1, r2) below the cutoff holds N (N - 1) / 2 pi (r2^2 - r1^2) / (L H)
//   (every annulus below half the smaller side lies inside the rectangle). In a dense packing the
//   measured all-pairs count beyond 6 d is within about 1 % of it (docs/performance.md). With
//   FarPairs::Counted they are counted instead, the whole triangle in every `reference_every`-th
//   snapshot (every snapshot when the cell is too small for the cell list), and all(r) =
//   counted(r) S_range / R for a range of S_range snapshots with R references in the window.
// - g = same / all per bin, 0 for a bin with no pairs. l is NaN when sum g = 0 (no vortex seen).
// - Standard error of l: snapshot k falls in block min(B' - 1, k B / expected_snapshots) of B'
//   contiguous blocks (B' = B = 10 unless extend_blocks added more of the same width); l_b from
//   each non-empty block's own g; SE = std(l_b, ddof = 1) / sqrt(#blocks used); NaN with fewer than
//   two usable blocks.
// - Cost: O(N) per snapshot with homogeneous far bins; O(N^2 / 2) pairs per reference snapshot
//   with counted ones (OpenMP over rows i, per-thread histograms). Counts are integers and the
//   homogeneous sums are added in snapshot order, so results are identical for every thread count.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/near_pairs.h"
#include "src/analysis/vortices.h"

namespace shearcell {

namespace pair_correlation_detail {
struct Binning;
}

/// How l weighs the bins: by g (the probability that two grains at r share a vortex, the default)
/// or by the same-vortex pair count itself (the mean distance of same-vortex pairs).
enum class PairWeight { Probability, Count };
/// What r is in l = sum (r + d) w / sum w: the centre distance (the default), or the gap from
/// contact, centre distance - d, so that r + d is the centre distance.
enum class PairDistance { Centres, Contact };
/// Where the all-pairs counts beyond `exact_within` come from: the homogeneous count of each
/// snapshot's cell (the default), or pairs counted in reference snapshots.
enum class FarPairs { Homogeneous, Counted };

struct PairCorrelationOptions {
  double r_max = 0.0;      ///< largest distance binned, in d (half the smaller side)
  double bin_width = 0.1;  ///< in d
  bool self_pairs = true;  ///< count the r = 0 self bin
  PairWeight weight = PairWeight::Probability;
  PairDistance distance = PairDistance::Centres;
  std::int64_t expected_snapshots = 100;  ///< sets the snapshot blocks of the standard error
  std::int64_t blocks = 10;
  FarPairs far_pairs =
      FarPairs::Counted;             ///< the engine's default is Homogeneous (analysis.far_pairs)
  std::int64_t reference_every = 1;  ///< counted far bins: all pairs in snapshots 0, k, 2k, ...
  double exact_within = 0.0;         ///< in d: the near bins, counted from a cell list
  std::int64_t near_every = 1;       ///< near bins counted in snapshots 0, k, 2k, ...
};

/// The reference interval k that keeps the all-pairs counting within `pair_budget` pair distances
/// over `snapshots` snapshots of `grains` grains: at least one reference snapshot, at most all.
std::int64_t reference_interval(std::int64_t grains, std::int64_t snapshots, double pair_budget);

struct PairCorrelationResult {
  std::vector<double> bin_centre;            ///< r, in d
  std::vector<double> g;                     ///< same / all (0 where all = 0)
  std::vector<std::int64_t> all_pairs;       ///< pairs counted per bin (0 where homogeneous)
  std::vector<double> all_pairs_per_window;  ///< all_pairs S / R: over all S snapshots
  std::int64_t reference_snapshots = 0;      ///< R (0 with homogeneous far bins)
  std::vector<std::int64_t> same_pairs;      ///< of which in a common vortex
  std::int64_t self_all = 0;                 ///< self bin (0 when self pairs are off)
  std::int64_t self_same = 0;
  double self_g = 0.0;
  double vortex_size = 0.0;               ///< l, in d
  double vortex_size_err = 0.0;           ///< block standard error of l
  std::vector<double> block_vortex_size;  ///< l_b per block (NaN for an empty block)
  std::int64_t snapshots = 0;
};

class PairCorrelationAccumulator {
 public:
  /// std::invalid_argument for non-positive widths or counts, or fewer than one bin.
  explicit PairCorrelationAccumulator(const PairCorrelationOptions& options);

  /// Adds one snapshot: positions by grain index in the cell, vortices as grain sets over the same
  /// indices (VortexDetector::vortex_sets()).
  void add_snapshot(std::span<const double> x, std::span<const double> y, const LeesEdwardsBox& box,
                    const VortexSets& vortices);

  std::int64_t snapshots() const { return snapshots_; }
  std::size_t bin_count() const { return static_cast<std::size_t>(bins_); }
  const PairCorrelationOptions& options() const { return options_; }

  PairCorrelationResult result() const;

  /// More snapshot blocks after the last, for a lengthened window: snapshot k then falls in block
  /// min(blocks - 1, k B / expected_snapshots) with B the laid-out count, so the blocks keep their
  /// width in snapshots. Existing counts stay; no more blocks than it has changes nothing.
  void extend_blocks(std::int64_t blocks);

  /// l = (sum_b (r_b + d) g_b + d self_g) / (sum_b g_b + self_g), d = 1; pass self_g = 0 to leave
  /// the self bin out. NaN when the denominator is 0. The default reading; result() applies the
  /// options' weight and distance.
  static double vortex_size(std::span<const double> bin_centre, std::span<const double> g,
                            double self_g);

  /// Checkpoint: names the counts under keys prefix + name through `archive` (a SavingArchive or
  /// LoadingArchive of src/engine/state_archive.h: any class with their `reals`, `integers` and
  /// `kLoading`). Loading expects an accumulator built with the same options and throws
  /// std::invalid_argument when the checkpoint's layout or array sizes differ from its own; the
  /// archive reports missing keys. After a failed load the accumulator is to be discarded.
  template <class Archive>
  void visit(Archive& archive, const std::string& prefix) {
    // The weight and distance readings change only l's formula, not the counts: not in the layout.
    std::vector<std::int64_t> layout = checkpoint_layout();
    std::vector<double> width = {options_.bin_width};
    archive.integers(prefix + "layout", layout);
    archive.reals(prefix + "bin_width", width);
    // A checkpoint whose layout has four entries was written when every snapshot counted all
    // pairs: the run continues so (reference interval 1), which is exactly how it began.
    if constexpr (Archive::kLoading) {
      if (layout.size() < kLayoutSize) count_far_pairs_and_near_pairs_every_snapshot();
      if (layout.size() == kEverySnapshotLayoutSize) count_all_pairs_in_every_snapshot();
      check_checkpoint_layout(layout, width);
    }
    std::vector<std::int64_t> snapshots = {snapshots_};
    archive.integers(prefix + "snapshots", snapshots);
    archive.integers(prefix + "block_snapshots", block_snapshots_);
    archive.integers(prefix + "all_pairs", block_all_);
    archive.integers(prefix + "same_pairs", block_same_);
    archive.integers(prefix + "self_all", block_self_all_);
    archive.integers(prefix + "self_same", block_self_same_);
    if constexpr (Archive::kLoading) {
      if (archive.integer_names(prefix + "reference_snapshots").empty())
        block_reference_snapshots_ = block_snapshots_;  // every snapshot was a reference
      else
        archive.integers(prefix + "reference_snapshots", block_reference_snapshots_);
    } else {
      archive.integers(prefix + "reference_snapshots", block_reference_snapshots_);
    }
    // Shorter layouts belong to runs whose far bins are counted and whose near bins are counted
    // in every snapshot: they have no homogeneous sums, and continue so.
    if (layout.size() >= kLayoutSize) {
      archive.integers(prefix + "near_snapshots", block_near_snapshots_);
      archive.reals(prefix + "homogeneous_pairs", block_homogeneous_);
    } else {
      block_near_snapshots_ = block_snapshots_;
    }
    if constexpr (Archive::kLoading) restore_checkpoint_counters(snapshots);
  }

 private:
  using Binning = pair_correlation_detail::Binning;
  /// Adds this snapshot's homogeneous count to the far bins of `block`.
  void add_homogeneous_far_bins(std::size_t n, const LeesEdwardsBox& box, const Binning& binning,
                                std::size_t block);
  /// The binning of the near bins alone (pairs beyond them fall outside).
  Binning near_binning(const Binning& binning) const;
  /// Adds the near bins' pairs: from the cell list, or from the whole triangle when the cell is
  /// too small for it.
  void count_near_bins(std::span<const double> x, std::span<const double> y,
                       const LeesEdwardsBox& box, const Binning& binning, std::int64_t* block_all);
  /// The near bins from the cell list built for this snapshot (OpenMP over runs of cells).
  void count_near_bins_from_cells(const LeesEdwardsBox& box, const Binning& binning,
                                  std::int64_t* block_all);
  /// OpenMP's thread count for the pair loops (1 without OpenMP).
  static int team_size();
  /// thread_histograms_ zeroed for `threads` teams of kCopies histograms of `bins` + 1 slots;
  /// returns the stride between histograms.
  std::size_t zero_thread_histograms(int threads, std::int32_t bins);
  /// The calling OpenMP thread's kCopies histograms.
  std::int64_t* own_histograms(std::size_t stride);
  /// Adds every thread's and copy's first `bins` slots into block_all.
  void merge_thread_histograms(int threads, std::size_t stride, std::int32_t bins,
                               std::int64_t* block_all) const;
  /// The whole triangle into bins [0, bins) (OpenMP over rows).
  void count_all_bins(std::span<const double> x, std::span<const double> y,
                      const LeesEdwardsBox& box, const Binning& binning, std::int64_t* block_all,
                      std::int32_t bins);
  /// The same-vortex and self counts of blocks [first, last), and all(r) for them.
  void summarise(std::size_t first, std::size_t last, std::vector<double>& all,
                 std::vector<std::int64_t>& same, std::int64_t& self_all,
                 std::int64_t& self_same) const;
  /// Bins, blocks, expected snapshots, self pairs, reference interval, near bins; then far pairs
  /// (0 counted, 1 homogeneous) and near interval unless the far bins are counted and the near
  /// bins counted in every snapshot; then the block count when extend_blocks added any. Four
  /// entries: all pairs in every snapshot; six or seven: counted far bins, near bins every time.
  std::vector<std::int64_t> checkpoint_layout() const;
  static constexpr std::size_t kEverySnapshotLayoutSize = 4;
  static constexpr std::size_t kLayoutSize = 8;
  void count_far_pairs_and_near_pairs_every_snapshot() {
    options_.far_pairs = FarPairs::Counted;
    options_.near_every = 1;
  }
  void count_all_pairs_in_every_snapshot() {
    options_.reference_every = 1;
    near_bins_ = bins_;  // every bin the range's own count, as then
  }
  void check_checkpoint_layout(const std::vector<std::int64_t>& layout,
                               const std::vector<double>& bin_width) const;
  /// Checks the loaded arrays' sizes against the layout, then sets the snapshot count.
  void restore_checkpoint_counters(const std::vector<std::int64_t>& snapshots);
  double size_of(const std::vector<double>& all, const std::vector<std::int64_t>& same,
                 std::int64_t self_all, std::int64_t self_same) const;

  /// Snapshot blocks: options_.blocks, or more after extend_blocks.
  std::int64_t block_count() const { return static_cast<std::int64_t>(block_snapshots_.size()); }

  PairCorrelationOptions options_;
  std::int32_t bins_;
  std::int32_t near_bins_;  ///< bins counted from the cell list

  // State (checkpointed): per block, per bin.
  std::int64_t snapshots_ = 0;
  std::vector<std::int64_t> block_snapshots_;
  std::vector<std::int64_t> block_all_;  ///< [block * bins + bin]
  std::vector<std::int64_t> block_same_;
  std::vector<std::int64_t> block_self_all_;
  std::vector<std::int64_t> block_self_same_;
  std::vector<std::int64_t> block_reference_snapshots_;
  std::vector<std::int64_t> block_near_snapshots_;  ///< snapshots whose near bins were counted
  std::vector<double> block_homogeneous_;           ///< [block * bins + bin], far bins only

  // Scratch reused every snapshot.
  std::vector<std::int32_t> grain_vortex_offsets_;  ///< per grain: its vortices (CSR)
  std::vector<std::int32_t> grain_vortices_;
  std::vector<std::int32_t> stamp_;
  NearPairCells near_pairs_;
  std::vector<std::int64_t> thread_histograms_;
};

}  // namespace shearcell
