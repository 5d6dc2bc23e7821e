#pragma once
// Granular vortices of one snapshot (Kharel & Rognon): clusters of kinematically jammed Delaunay
// triangles.
//
// - Every Delaunay edge (i, j), each once, carries the relative normal velocity
//   |(v_j - v_i) . n_ij|, with n_ij and v_j - v_i from the Lees–Edwards `separation` and
//   `relative_velocity` (so a pair across the sheared boundary is seen in one frame).
// - A triangle is jammed when each of its three edges is strictly below the mean over all edges.
// - Jammed triangles sharing an edge (two grains) belong to the same vortex (union–find).
// - A vortex is the set of grains that are vertices of its triangles. Two vortices touching at a
//   single grain stay distinct, as in the paper's rule, and that grain belongs to both: vortex
//   sizes count it in each, the fraction of grains in vortices counts it once, and two grains are
//   "in the same vortex" when some vortex holds both.
// - Labels: by size (grains) descending, then by the vortex's sorted grain list, lexicographically
//   ascending (so first by smallest grain index, as freud orders clusters). Deterministic.
// - All buffers are kept between snapshots: after the first snapshot of a given size, detect()
//   allocates nothing.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/periodic_triangulation.h"
#include "src/analysis/union_find.h"

namespace shearcell {

/// Vortices as grain sets, compressed rows: vortex v holds grains[offsets[v] .. offsets[v + 1]),
/// ascending. A view: valid while its owner is unchanged.
struct VortexSets {
  std::span<const std::int32_t> offsets;  ///< vortex count + 1 entries (or none: no vortex)
  std::span<const std::int32_t> grains;
  std::size_t count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::span<const std::int32_t> vortex(std::size_t label) const {
    return grains.subspan(offsets[label], offsets[label + 1] - offsets[label]);
  }
};

class VortexDetector {
 public:
  /// Detects the vortices of one snapshot; returns their number. x, y, vx, vy are indexed by grain
  /// (positions in the cell, velocities in the lab frame: the box's shear rate corrects pairs
  /// across the y boundary). std::invalid_argument on mismatched sizes or an inconsistent
  /// triangulation.
  ///
  /// `touching_radius`, when given (one radius per grain), sets the jamming threshold to the mean
  /// over the Delaunay edges whose grains touch (centre distance below the sum of radii) instead of
  /// over all edges: the paper's "all pairs of neighbouring grains" read as contacts.
  std::size_t detect(std::span<const double> x, std::span<const double> y,
                     std::span<const double> vx, std::span<const double> vy,
                     const LeesEdwardsBox& box, const PeriodicTriangulation& triangulation,
                     std::span<const double> touching_radius = {});

  /// The clustering step alone: vortices of the given jammed triangles (nonzero = jammed) of
  /// `triangulation` over grains 0..grain_count-1. detect() ends with it; exposed for tests and for
  /// other jamming criteria. The edge statistics of the last detect() are left as they were.
  std::size_t cluster(const PeriodicTriangulation& triangulation,
                      std::span<const std::uint8_t> jammed, std::size_t grain_count);

  // Results of the last detect() / cluster().
  std::size_t vortex_count() const { return vortex_sizes_.size(); }
  /// Grains per vortex, by label (so descending).
  std::span<const std::int32_t> vortex_sizes() const { return vortex_sizes_; }
  std::span<const std::int32_t> vortex_grains(std::size_t label) const {
    return vortex_sets().vortex(label);
  }
  VortexSets vortex_sets() const { return {vortex_offsets_, vortex_grains_}; }
  /// Per grain: the smallest label (largest vortex) holding it, -1 if none.
  std::span<const std::int32_t> grain_label() const { return grain_label_; }
  /// Per triangle: its vortex label, -1 if not jammed.
  std::span<const std::int32_t> triangle_label() const { return triangle_label_; }
  /// Per triangle: 1 if jammed.
  std::span<const std::uint8_t> jammed() const { return jammed_; }
  /// Per triangle slot 3 t + k: relative normal velocity of the edge opposite vertex k of t.
  std::span<const double> edge_normal_velocity() const { return slot_velocity_; }
  /// The jamming threshold, in d / t_i: the mean relative normal velocity over all edges (each
  /// once), or over the touching ones when detect() was given radii.
  double mean_normal_velocity() const { return mean_normal_velocity_; }
  std::size_t edge_count() const { return edge_count_; }
  std::size_t jammed_count() const { return jammed_count_; }
  /// Grains in at least one vortex, and their fraction of all grains.
  std::size_t grains_in_vortices() const { return grains_in_vortices_; }
  double fraction_in_vortices() const {
    return grain_label_.empty() ? 0.0
                                : static_cast<double>(grains_in_vortices_) /
                                      static_cast<double>(grain_label_.size());
  }

 private:
  // The steps of cluster(), in order, over the member buffers below.
  /// Joins jammed triangles across common edges; dense cluster ids in order of first triangle.
  std::int32_t join_jammed_triangles(const PeriodicTriangulation& triangulation,
                                     std::size_t grain_count);
  /// Each cluster's sorted, distinct grains (cluster_offsets_, cluster_grains_); their count.
  std::int32_t collect_cluster_grains(const PeriodicTriangulation& triangulation,
                                      std::size_t grain_count, std::int32_t clusters);
  /// cluster_order_: the clusters in label order (size descending, then grain lists).
  void order_clusters(std::size_t grain_count, std::int32_t clusters);
  /// Vortices, triangle and grain labels from cluster_order_.
  void assign_labels(std::size_t triangles, std::size_t grain_count, std::int32_t clusters,
                     std::int32_t grains_in_clusters);

  // Edge statistics.
  std::vector<double> slot_velocity_;
  std::vector<std::uint8_t> jammed_;
  double mean_normal_velocity_ = 0.0;
  std::size_t edge_count_ = 0;
  std::size_t jammed_count_ = 0;

  // Clustering scratch.
  UnionFind triangle_sets_;
  std::vector<std::int32_t> cluster_of_root_;   ///< per triangle root: dense cluster id
  std::vector<std::int32_t> triangle_cluster_;  ///< per triangle: dense cluster id or -1
  std::vector<std::int32_t> bucket_start_;      ///< counting-sort offsets
  std::vector<std::int32_t> by_grain_cluster_;  ///< memberships sorted by grain: their cluster
  std::vector<std::int32_t> by_grain_grain_;    ///< ... and their grain
  std::vector<std::int32_t> cluster_grains_;    ///< memberships grouped by cluster, grains sorted
  std::vector<std::int32_t> cluster_offsets_;
  std::vector<std::int32_t> size_start_;     ///< counting-sort offsets by cluster size
  std::vector<std::int32_t> cluster_order_;  ///< clusters sorted into label order
  std::vector<std::int32_t> label_of_cluster_;

  // Results.
  std::vector<std::int32_t> vortex_offsets_;
  std::vector<std::int32_t> vortex_grains_;
  std::vector<std::int32_t> vortex_sizes_;
  std::vector<std::int32_t> grain_label_;
  std::vector<std::int32_t> triangle_label_;
  std::size_t grains_in_vortices_ = 0;
};

/// Vortex statistics over many snapshots: mean count, mean fraction of grains in vortices and the
/// distribution of sizes. Integer sums only, so it is exact and checkpointable.
class VortexStatistics {
 public:
  void add(const VortexDetector& snapshot);
  std::int64_t snapshots() const { return snapshots_; }
  double mean_vortex_count() const;
  /// Sum over snapshots of grains in vortices over the sum of grains.
  double mean_fraction_in_vortices() const;
  /// Mean grains per vortex over all vortices seen.
  double mean_vortex_size() const;
  /// size_histogram()[s]: vortices of s grains seen over all snapshots.
  std::span<const std::int64_t> size_histogram() const { return size_histogram_; }

  /// Checkpoint: names the sums under keys prefix + name through `archive` (a SavingArchive or
  /// LoadingArchive of src/engine/state_archive.h: any class with their `integers` and
  /// `kLoading`). Loading throws std::invalid_argument for malformed totals; the archive reports
  /// missing keys.
  template <class Archive>
  void visit(Archive& archive, const std::string& prefix) {
    std::vector<std::int64_t> totals = {snapshots_, vortices_, grains_in_vortices_, grains_,
                                        vortex_grains_};
    archive.integers(prefix + "totals", totals);
    archive.integers(prefix + "size_histogram", size_histogram_);
    if constexpr (Archive::kLoading) restore_totals(totals, prefix);
  }

 private:
  void restore_totals(const std::vector<std::int64_t>& totals, const std::string& prefix);

  std::int64_t snapshots_ = 0;
  std::int64_t vortices_ = 0;
  std::int64_t grains_in_vortices_ = 0;
  std::int64_t grains_ = 0;
  std::int64_t vortex_grains_ = 0;
  std::vector<std::int64_t> size_histogram_;
};

}  // namespace shearcell
