#pragma once
// Work units of one parallel pass, shared out so that a slow core does not hold up the team.
//
// Each thread owns a contiguous share of the units and works through it from the front, so from
// step to step a thread touches the same grains and pairs and finds them in its own L2. A thread
// whose share is done takes units, one at a time, from the back of another thread's share. On a
// shared or throttled machine the cores need not run at the same speed, and a static split then
// makes the fast core wait for the slow one every step; with equal cores a thread steals nothing
// but its partner's last units, so the shares cost nothing measurable there. `FullStep/*/threads:2`
// (bench_kernels) guards both cases.
//
// Which thread runs a unit changes nothing in the results: every unit writes its own outputs and
// its own entry of any per-unit reduction, which the caller sums in unit order afterwards.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace shearcell {

class WorkShares {
 public:
  WorkShares() = default;
  // A copy (of a Simulation, say) gets its own, empty, shares: they only live through one pass.
  WorkShares(const WorkShares&) {}
  WorkShares& operator=(const WorkShares&) { return *this; }

  /// Splits units [0, boundary(threads)) into `threads` shares [boundary(t), boundary(t + 1)).
  /// Called outside the parallel region. boundary(0) must be 0 and boundary must not decrease.
  template <class Boundary>
  void reset(int threads, Boundary boundary) {
    if (threads > capacity_) {
      shares_ = std::make_unique<Share[]>(static_cast<std::size_t>(threads));
      capacity_ = threads;
    }
    threads_ = threads;
    for (int t = 0; t < threads; ++t)
      shares_[t].range.store(pack(boundary(t), boundary(t + 1)), std::memory_order_relaxed);
  }

  /// Thread t's next run of units [first, last): from the front of its own share, half of what is
  /// left there (so a thread's blocks run on across units, and the claims shrink toward the end;
  /// all of it when reset for one thread), or else one unit from the back of another's share.
  /// False when every unit is taken. A team smaller than the `threads` of reset (a nested region)
  /// still runs every unit: the shares of missing threads are taken from the back.
  bool next(int t, std::size_t& first, std::size_t& last) {
    if (t < threads_ && take_front(shares_[t], threads_ == 1, first, last)) return true;
    for (int k = 1; k <= threads_; ++k) {
      const int victim = (t + k) % threads_;
      if (take_back(shares_[victim], first)) {
        last = first + 1;
        return true;
      }
    }
    return false;
  }

 private:
  // A share is one word, front in the low half and back (one past the last unit) in the high
  // half, so that the owner and a thief can never take the same unit.
  struct alignas(64) Share {
    std::atomic<std::uint64_t> range{0};
  };
  static std::uint64_t pack(std::size_t front, std::size_t back) {
    return static_cast<std::uint64_t>(front) | (static_cast<std::uint64_t>(back) << 32);
  }
  static std::size_t front_of(std::uint64_t r) { return static_cast<std::size_t>(r & 0xFFFFFFFFu); }
  static std::size_t back_of(std::uint64_t r) { return static_cast<std::size_t>(r >> 32); }

  static bool take_front(Share& s, bool alone, std::size_t& first, std::size_t& last) {
    std::uint64_t r = s.range.load(std::memory_order_relaxed);
    while (front_of(r) < back_of(r)) {
      // Alone, nobody takes from the back: the whole share in one run.
      const std::size_t left = back_of(r) - front_of(r);
      const std::size_t claim = alone ? left : std::max<std::size_t>(1, left / 2);
      if (s.range.compare_exchange_weak(r, pack(front_of(r) + claim, back_of(r)),
                                        std::memory_order_relaxed)) {
        first = front_of(r);
        last = first + claim;
        return true;
      }
    }
    return false;
  }
  static bool take_back(Share& s, std::size_t& unit) {
    std::uint64_t r = s.range.load(std::memory_order_relaxed);
    while (front_of(r) < back_of(r)) {
      if (s.range.compare_exchange_weak(r, pack(front_of(r), back_of(r) - 1),
                                        std::memory_order_relaxed)) {
        unit = back_of(r) - 1;
        return true;
      }
    }
    return false;
  }

  std::unique_ptr<Share[]> shares_;
  int capacity_ = 0;
  int threads_ = 0;
};

}  // namespace shearcell
