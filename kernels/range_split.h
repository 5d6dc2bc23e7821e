#pragma once
// [0, n) split into `parts` contiguous shares, in order: share t is [cut(t), cut(t + 1)) with
// cut(k) = n k / parts, rounded down. Shares differ in size by one at most, and the cuts depend on
// n and parts alone, so a static split is the same on every run. The one rule for every split of
// a range over threads (thread_team.h, the passes' starting shares, the pair pass's balance).
#include <cstddef>
#include <utility>

namespace shearcell {

/// Cut k of [0, n) into `parts` shares, 0 <= k <= parts: n k / parts.
constexpr std::size_t split_point(std::size_t n, int k, int parts) {
  return n * static_cast<std::size_t>(k) / static_cast<std::size_t>(parts);
}

/// Share t of [0, n) cut into `parts` shares: [first, last).
constexpr std::pair<std::size_t, std::size_t> split_range(std::size_t n, int t, int parts) {
  return {split_point(n, t, parts), split_point(n, t + 1, parts)};
}

}  // namespace shearcell
