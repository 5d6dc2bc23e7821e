#pragma once
// Disjoint sets over the integers 0..n-1 (union by size, path halving), used to join jammed
// triangles into vortices. The partition it produces does not depend on the order of the unions;
// which element ends up as a set's root does, so callers must not expose roots as labels (the
// vortex detector relabels its clusters by size).
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace shearcell {

class UnionFind {
 public:
  UnionFind() = default;
  explicit UnionFind(std::size_t element_count) { reset(element_count); }

  /// Makes element_count singletons. Reuses the storage of earlier calls: no allocation unless the
  /// count exceeds every earlier one.
  void reset(std::size_t element_count) {
    parent_.resize(element_count);
    std::iota(parent_.begin(), parent_.end(), std::int32_t{0});
    set_size_.assign(element_count, 1);
  }

  std::size_t size() const { return parent_.size(); }

  /// Root of the set holding `element`. Path halving keeps later look-ups near constant time.
  std::int32_t find(std::int32_t element) {
    while (parent_[element] != element) {
      parent_[element] = parent_[parent_[element]];
      element = parent_[element];
    }
    return element;
  }

  /// Joins the sets of a and b. Returns false when they were already one set.
  bool unite(std::int32_t a, std::int32_t b) {
    std::int32_t root_a = find(a);
    std::int32_t root_b = find(b);
    if (root_a == root_b) return false;
    // The larger set absorbs the smaller (depth stays logarithmic); equal sizes: the smaller index
    // stays root, so the forest itself is reproducible for a given union order.
    if (set_size_[root_a] < set_size_[root_b] ||
        (set_size_[root_a] == set_size_[root_b] && root_b < root_a)) {
      std::swap(root_a, root_b);
    }
    parent_[root_b] = root_a;
    set_size_[root_a] += set_size_[root_b];
    return true;
  }

  /// Number of elements in the set holding `element`.
  std::int32_t set_size(std::int32_t element) { return set_size_[find(element)]; }

 private:
  std::vector<std::int32_t> parent_;
  std::vector<std::int32_t> set_size_;  ///< valid at roots only
};

}  // namespace shearcell
