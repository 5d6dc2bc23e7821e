#pragma once
// Moves doubles by a few units in the last place, in a random direction: points just off a circle
// or a line, where the floating-point filters of the predicates must abstain.
#include <cmath>
#include <limits>
#include <random>

namespace shearcell::test_support {

class UlpNudge {
 public:
  explicit UlpNudge(unsigned seed) : rng_(seed) {}
  /// v moved by 1 to 4 ulps, up or down with equal odds.
  double operator()(double v) {
    const double direction = up_(rng_) ? std::numeric_limits<double>::infinity()
                                       : -std::numeric_limits<double>::infinity();
    for (int k = ulps_(rng_); k > 0; --k) v = std::nextafter(v, direction);
    return v;
  }

 private:
  std::mt19937_64 rng_;
  std::uniform_int_distribution<int> ulps_{1, 4};
  std::bernoulli_distribution up_{0.5};
};

}  // namespace shearcell::test_support
