#include "src/analysis/vortices.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace shearcell {
namespace {

// Slot of triangle `other` that holds the edge {a, b} shared with `triangle` (opposite its vertex
// `slot`), or -1. The vertex check matters in small periodic cells, where two triangles can share
// two different edges; `other == triangle` (a triangle wrapping onto itself) must not match itself.
int mate_slot(const PeriodicTriangulation& triangulation, std::int32_t triangle, int slot,
              std::int32_t other, std::int32_t a, std::int32_t b) {
  const auto& vertices = triangulation.triangles[other];
  const auto& across = triangulation.neighbors[other];
  for (int k = 0; k < 3; ++k) {
    if (across[k] != triangle || (other == triangle && k == slot)) continue;
    const std::int32_t p = vertices[(k + 1) % 3];
    const std::int32_t q = vertices[(k + 2) % 3];
    if ((p == a && q == b) || (p == b && q == a)) return k;
  }
  return -1;
}

}  // namespace

std::size_t VortexDetector::detect(std::span<const double> x, std::span<const double> y,
                                   std::span<const double> vx, std::span<const double> vy,
                                   const LeesEdwardsBox& box,
                                   const PeriodicTriangulation& triangulation,
                                   std::span<const double> touching_radius) {
  const std::size_t grains = x.size();
  if (y.size() != grains || vx.size() != grains || vy.size() != grains) {
    throw std::invalid_argument("vortices: x, y, vx, vy must have one entry per grain");
  }
  if (!touching_radius.empty() && touching_radius.size() != grains) {
    throw std::invalid_argument("vortices: touching_radius must have one entry per grain");
  }
  const std::size_t triangles = triangulation.size();
  if (triangulation.neighbors.size() != triangles) {
    throw std::invalid_argument("vortices: triangulation has " + std::to_string(triangles) +
                                " triangles but " + std::to_string(triangulation.neighbors.size()) +
                                " neighbour rows");
  }
  const auto triangle_count = static_cast<std::int32_t>(triangles);
  const auto grain_count = static_cast<std::int32_t>(grains);

  // NaN marks a slot no edge has reached; it compares false, so such a triangle is never jammed.
  slot_velocity_.assign(3 * triangles, std::numeric_limits<double>::quiet_NaN());
  double velocity_sum = 0.0;  // over the edges that set the threshold
  std::size_t edges = 0, threshold_edges = 0;
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    const auto& vertices = triangulation.triangles[t];
    for (const std::int32_t v : vertices) {
      if (v < 0 || v >= grain_count) {
        throw std::invalid_argument("vortices: triangle " + std::to_string(t) + " has vertex " +
                                    std::to_string(v) + " outside 0.." +
                                    std::to_string(grain_count - 1));
      }
    }
    for (int k = 0; k < 3; ++k) {
      const std::int32_t other = triangulation.neighbors[t][k];
      if (other >= triangle_count) {
        throw std::invalid_argument("vortices: triangle " + std::to_string(t) + " has neighbour " +
                                    std::to_string(other));
      }
      if (other >= 0 && other < t) continue;  // the edge was measured from `other`
      const std::int32_t a = vertices[(k + 1) % 3];
      const std::int32_t b = vertices[(k + 2) % 3];
      int mate = -1;
      if (other >= 0) {
        mate = mate_slot(triangulation, t, k, other, a, b);
        if (mate < 0) {
          throw std::invalid_argument("vortices: triangles " + std::to_string(t) + " and " +
                                      std::to_string(other) +
                                      " are neighbours without a common edge");
        }
        if (other == t && mate < k) continue;  // the same edge, seen from its other slot
      }
      const PairSeparation separation_ab = separation(box, x[a], y[a], x[b], y[b]);
      double dvx = 0.0, dvy = 0.0;
      relative_velocity(box, separation_ab.image, vx[a], vy[a], vx[b], vy[b], dvx, dvy);
      const double distance_squared =
          separation_ab.dx * separation_ab.dx + separation_ab.dy * separation_ab.dy;
      const double normal_velocity =
          distance_squared > 0.0 ? std::abs(dvx * separation_ab.dx + dvy * separation_ab.dy) /
                                       std::sqrt(distance_squared)
                                 : 0.0;
      slot_velocity_[3 * static_cast<std::size_t>(t) + k] = normal_velocity;
      if (mate >= 0) slot_velocity_[3 * static_cast<std::size_t>(other) + mate] = normal_velocity;
      if (touching_radius.empty()) {
        velocity_sum += normal_velocity;
        ++threshold_edges;
      } else {
        const double contact = touching_radius[a] + touching_radius[b];
        if (distance_squared < contact * contact) {
          velocity_sum += normal_velocity;
          ++threshold_edges;
        }
      }
      ++edges;
    }
  }
  edge_count_ = edges;
  mean_normal_velocity_ =
      threshold_edges > 0 ? velocity_sum / static_cast<double>(threshold_edges) : 0.0;

  jammed_.resize(triangles);
  const double threshold = mean_normal_velocity_;
  for (std::size_t t = 0; t < triangles; ++t) {
    const double* slot = slot_velocity_.data() + 3 * t;
    // Non-short-circuit: the three comparisons are unpredictable, a branch on each would stall.
    jammed_[t] = (slot[0] < threshold) & (slot[1] < threshold) & (slot[2] < threshold);
  }
  return cluster(triangulation, jammed_, grains);
}

std::size_t VortexDetector::cluster(const PeriodicTriangulation& triangulation,
                                    std::span<const std::uint8_t> jammed, std::size_t grain_count) {
  const std::size_t triangles = triangulation.size();
  if (jammed.size() != triangles || triangulation.neighbors.size() != triangles) {
    throw std::invalid_argument("vortices: one jammed flag and one neighbour row per triangle");
  }
  if (jammed.data() != jammed_.data()) jammed_.assign(jammed.begin(), jammed.end());
  // Upper bounds (every triangle jammed, each its own cluster), so that the buffers sized by this
  // snapshot's cluster count never grow again for triangulations of the same size.
  cluster_offsets_.reserve(triangles + 1);
  cluster_order_.reserve(triangles);
  label_of_cluster_.reserve(triangles + 1);
  size_start_.reserve(grain_count + 2);
  vortex_offsets_.reserve(triangles + 1);
  vortex_sizes_.reserve(triangles);
  by_grain_cluster_.reserve(3 * triangles);
  by_grain_grain_.reserve(3 * triangles);
  cluster_grains_.reserve(3 * triangles);
  vortex_grains_.reserve(3 * triangles);
  const std::int32_t clusters = join_jammed_triangles(triangulation, grain_count);
  const std::int32_t grains_in_clusters =
      collect_cluster_grains(triangulation, grain_count, clusters);
  order_clusters(grain_count, clusters);
  assign_labels(triangles, grain_count, clusters, grains_in_clusters);
  return static_cast<std::size_t>(clusters);
}

std::int32_t VortexDetector::join_jammed_triangles(const PeriodicTriangulation& triangulation,
                                                   std::size_t grain_count) {
  const std::size_t triangles = triangulation.size();
  const auto triangle_count = static_cast<std::int32_t>(triangles);
  const auto grain_limit = static_cast<std::int32_t>(grain_count);

  // Jammed triangles across a common edge join one cluster.
  triangle_sets_.reset(triangles);
  std::size_t jammed_count = 0;
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    if (!jammed_[t]) continue;
    ++jammed_count;
    for (int k = 0; k < 3; ++k) {
      const std::int32_t other = triangulation.neighbors[t][k];
      if (other > t && other < triangle_count && jammed_[other]) triangle_sets_.unite(t, other);
    }
    for (const std::int32_t v : triangulation.triangles[t]) {
      if (v < 0 || v >= grain_limit) {
        throw std::invalid_argument("vortices: triangle " + std::to_string(t) + " has vertex " +
                                    std::to_string(v) + " outside the grains");
      }
    }
  }
  jammed_count_ = jammed_count;

  // Dense cluster ids, in order of each cluster's first triangle.
  cluster_of_root_.assign(triangles, -1);
  triangle_cluster_.resize(triangles);
  std::int32_t clusters = 0;
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    if (!jammed_[t]) {
      triangle_cluster_[t] = -1;
      continue;
    }
    const std::int32_t root = triangle_sets_.find(t);
    if (cluster_of_root_[root] < 0) cluster_of_root_[root] = clusters++;
    triangle_cluster_[t] = cluster_of_root_[root];
  }

  return clusters;
}

std::int32_t VortexDetector::collect_cluster_grains(const PeriodicTriangulation& triangulation,
                                                    std::size_t grain_count,
                                                    std::int32_t clusters) {
  const auto triangle_count = static_cast<std::int32_t>(triangulation.size());
  // Memberships (cluster, grain), three per jammed triangle, sorted by cluster then grain with two
  // counting sorts (linear time, no comparisons), then duplicates removed: a grain is a vertex of
  // several triangles of the same cluster.
  const std::size_t memberships = 3 * jammed_count_;
  bucket_start_.assign(grain_count + 1, 0);
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    if (!jammed_[t]) continue;
    for (const std::int32_t v : triangulation.triangles[t]) ++bucket_start_[v + 1];
  }
  std::partial_sum(bucket_start_.begin(), bucket_start_.end(), bucket_start_.begin());
  by_grain_cluster_.resize(memberships);
  by_grain_grain_.resize(memberships);
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    if (!jammed_[t]) continue;
    for (const std::int32_t v : triangulation.triangles[t]) {
      const std::int32_t position = bucket_start_[v]++;
      by_grain_cluster_[position] = triangle_cluster_[t];
      by_grain_grain_[position] = v;
    }
  }

  cluster_offsets_.assign(static_cast<std::size_t>(clusters) + 1, 0);
  for (std::size_t m = 0; m < memberships; ++m) ++cluster_offsets_[by_grain_cluster_[m] + 1];
  std::partial_sum(cluster_offsets_.begin(), cluster_offsets_.end(), cluster_offsets_.begin());
  label_of_cluster_.assign(cluster_offsets_.begin(), cluster_offsets_.end() - 1);  // fill cursor
  cluster_grains_.resize(memberships);
  for (std::size_t m = 0; m < memberships; ++m) {
    cluster_grains_[label_of_cluster_[by_grain_cluster_[m]]++] = by_grain_grain_[m];
  }
  std::int32_t read = 0;
  std::int32_t write = 0;
  for (std::int32_t c = 0; c < clusters; ++c) {
    const std::int32_t end = cluster_offsets_[c + 1];
    cluster_offsets_[c] = write;
    std::int32_t previous = -1;
    for (; read < end; ++read) {
      const std::int32_t grain = cluster_grains_[read];
      if (grain != previous) cluster_grains_[write++] = grain;
      previous = grain;
    }
  }
  cluster_offsets_[clusters] = write;

  return write;
}

void VortexDetector::order_clusters(std::size_t grain_count, std::int32_t clusters) {
  // Label order: more grains first; equal sizes by sorted grain list (smallest grain first). Two
  // clusters never have the same list in a valid triangulation; the cluster id settles it anyway.
  // Two stable counting sorts (by smallest grain, then by size descending) do it in linear time;
  // only runs equal in both keys (clusters touching at their smallest grain) need comparisons.
  const auto grains_of = [this](std::int32_t c) {
    return std::span<const std::int32_t>(cluster_grains_.data() + cluster_offsets_[c],
                                         cluster_grains_.data() + cluster_offsets_[c + 1]);
  };
  const auto size_of = [this](std::int32_t c) {
    return cluster_offsets_[c + 1] - cluster_offsets_[c];
  };
  const auto smallest_of = [this](std::int32_t c) { return cluster_grains_[cluster_offsets_[c]]; };
  std::vector<std::int32_t>& by_smallest = label_of_cluster_;  // scratch until the labels are set
  by_smallest.resize(clusters);
  bucket_start_.assign(grain_count + 1, 0);
  for (std::int32_t c = 0; c < clusters; ++c) ++bucket_start_[smallest_of(c) + 1];
  std::partial_sum(bucket_start_.begin(), bucket_start_.end(), bucket_start_.begin());
  for (std::int32_t c = 0; c < clusters; ++c) by_smallest[bucket_start_[smallest_of(c)]++] = c;
  // Sizes run from 3 to at most the grain count; size_start_[s] = clusters larger than s.
  std::int32_t largest = 0;
  for (std::int32_t c = 0; c < clusters; ++c) largest = std::max(largest, size_of(c));
  size_start_.assign(static_cast<std::size_t>(largest) + 2, 0);
  for (std::int32_t c = 0; c < clusters; ++c) ++size_start_[size_of(c)];
  std::int32_t larger = 0;
  for (std::int32_t size = largest + 1; size-- > 0;) {
    const std::int32_t of_this_size = size_start_[size];
    size_start_[size] = larger;
    larger += of_this_size;
  }
  cluster_order_.resize(clusters);
  for (const std::int32_t c : by_smallest) cluster_order_[size_start_[size_of(c)]++] = c;
  for (std::int32_t begin = 0; begin < clusters;) {
    std::int32_t end = begin + 1;
    while (end < clusters && size_of(cluster_order_[end]) == size_of(cluster_order_[begin]) &&
           smallest_of(cluster_order_[end]) == smallest_of(cluster_order_[begin])) {
      ++end;
    }
    if (end - begin > 1) {
      std::sort(cluster_order_.begin() + begin, cluster_order_.begin() + end,
                [&](std::int32_t a, std::int32_t b) {
                  const auto grains_a = grains_of(a);
                  const auto grains_b = grains_of(b);
                  if (std::lexicographical_compare(grains_a.begin(), grains_a.end(),
                                                   grains_b.begin(), grains_b.end())) {
                    return true;
                  }
                  if (std::lexicographical_compare(grains_b.begin(), grains_b.end(),
                                                   grains_a.begin(), grains_a.end())) {
                    return false;
                  }
                  return a < b;
                });
    }
    begin = end;
  }
}

void VortexDetector::assign_labels(std::size_t triangles, std::size_t grain_count,
                                   std::int32_t clusters, std::int32_t grains_in_clusters) {
  const auto grains_of = [this](std::int32_t c) {
    return std::span<const std::int32_t>(cluster_grains_.data() + cluster_offsets_[c],
                                         cluster_grains_.data() + cluster_offsets_[c + 1]);
  };
  label_of_cluster_.resize(clusters);
  vortex_offsets_.resize(static_cast<std::size_t>(clusters) + 1);
  vortex_sizes_.resize(clusters);
  vortex_grains_.resize(grains_in_clusters);
  vortex_offsets_[0] = 0;
  for (std::int32_t label = 0; label < clusters; ++label) {
    const std::int32_t c = cluster_order_[label];
    label_of_cluster_[c] = label;
    const auto members = grains_of(c);
    std::copy(members.begin(), members.end(), vortex_grains_.begin() + vortex_offsets_[label]);
    vortex_sizes_[label] = static_cast<std::int32_t>(members.size());
    vortex_offsets_[label + 1] = vortex_offsets_[label] + vortex_sizes_[label];
  }

  triangle_label_.resize(triangles);
  for (std::size_t t = 0; t < triangles; ++t) {
    triangle_label_[t] = triangle_cluster_[t] < 0 ? -1 : label_of_cluster_[triangle_cluster_[t]];
  }
  grain_label_.assign(grain_count, -1);
  std::size_t in_vortices = 0;
  for (std::int32_t label = 0; label < clusters; ++label) {
    for (std::int32_t m = vortex_offsets_[label]; m < vortex_offsets_[label + 1]; ++m) {
      std::int32_t& owner = grain_label_[vortex_grains_[m]];
      if (owner < 0) {
        owner = label;
        ++in_vortices;
      }
    }
  }
  grains_in_vortices_ = in_vortices;
}

void VortexStatistics::add(const VortexDetector& snapshot) {
  ++snapshots_;
  vortices_ += static_cast<std::int64_t>(snapshot.vortex_count());
  grains_in_vortices_ += static_cast<std::int64_t>(snapshot.grains_in_vortices());
  grains_ += static_cast<std::int64_t>(snapshot.grain_label().size());
  for (const std::int32_t size : snapshot.vortex_sizes()) {
    vortex_grains_ += size;
    if (static_cast<std::size_t>(size) >= size_histogram_.size()) size_histogram_.resize(size + 1);
    ++size_histogram_[size];
  }
}

double VortexStatistics::mean_vortex_count() const {
  return snapshots_ > 0 ? static_cast<double>(vortices_) / static_cast<double>(snapshots_) : 0.0;
}

double VortexStatistics::mean_fraction_in_vortices() const {
  return grains_ > 0 ? static_cast<double>(grains_in_vortices_) / static_cast<double>(grains_)
                     : 0.0;
}

double VortexStatistics::mean_vortex_size() const {
  return vortices_ > 0 ? static_cast<double>(vortex_grains_) / static_cast<double>(vortices_) : 0.0;
}

void VortexStatistics::restore_totals(const std::vector<std::int64_t>& totals,
                                      const std::string& prefix) {
  if (totals.size() != 5) {
    throw std::invalid_argument("vortex statistics checkpoint: missing or malformed " + prefix +
                                "totals / size_histogram");
  }
  snapshots_ = totals[0];
  vortices_ = totals[1];
  grains_in_vortices_ = totals[2];
  grains_ = totals[3];
  vortex_grains_ = totals[4];
}

}  // namespace shearcell
