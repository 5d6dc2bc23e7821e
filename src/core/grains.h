#pragma once
// Per-grain state, structure of arrays: one aligned array per quantity, indexed by the grain's
// current slot. Slots are permuted along the cell curve every few list rebuilds for locality;
// `id` is the grain's permanent name (output is always written in id order).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "src/core/aligned_vector.h"

namespace shearcell {

struct Grains {
  AlignedVector<double> x, y;    ///< position in the cell [0, L) x [0, H), in d
  AlignedVector<double> vx, vy;  ///< lab-frame velocity, half a step behind x (leapfrog)
  AlignedVector<double> omega;   ///< angular velocity (frictional scenes only; else empty)
  /// v(n + 1) estimated as v(n + 1/2) + dt/2 a(n): what the dashpot and the tangential spring see,
  /// so the velocity-dependent forces carry no half-step lag (their error is O(dt^2)). While the
  /// engine steps, the current values live in the grain view: see
  /// Simulation::sync_velocity_estimates.
  AlignedVector<double> vx_est, vy_est, omega_est;
  AlignedVector<double> radius;  ///< in d
  AlignedVector<double> mass, inv_mass;
  AlignedVector<double> inv_inertia;       ///< frictional scenes only
  AlignedVector<double> skin_ux, skin_uy;  ///< non-affine displacement since the last list build
  AlignedVector<double> displacement_y;    ///< own accumulated y motion since the start of shear
  AlignedVector<std::int64_t> id;

  std::size_t size() const { return x.size(); }
  bool rotates() const { return !omega.empty(); }

  void resize(std::size_t n, bool rotation) {
    for (auto* a : real_arrays()) a->assign(n, 0.0);
    if (!rotation) {
      omega.clear();
      omega_est.clear();
      inv_inertia.clear();
    }
    id.assign(n, 0);
  }

  /// Every per-grain real array, in a fixed order (permutation and checkpointing walk this list).
  std::vector<AlignedVector<double>*> real_arrays() {
    return {&x,      &y,    &vx,       &vy,          &omega,   &vx_est,  &vy_est,        &omega_est,
            &radius, &mass, &inv_mass, &inv_inertia, &skin_ux, &skin_uy, &displacement_y};
  }
  static std::vector<const char*> real_array_names() {
    return {"x",        "y",           "vx",        "vy",      "omega",
            "vx_est",   "vy_est",      "omega_est", "radius",  "mass",
            "inv_mass", "inv_inertia", "skin_ux",   "skin_uy", "displacement_y"};
  }
};

/// A per-slot array in id order, as output is written: by_id[id[k]] = value(by_slot[k]) for every
/// slot k (a copy, or a conversion to user units); by_id is resized to the grain count.
template <class Value = std::identity>
void gather_in_id_order(const Grains& grains, std::span<const double> by_slot,
                        std::vector<double>& by_id, const Value& value = {}) {
  const std::size_t n = grains.size();
  by_id.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    by_id[static_cast<std::size_t>(grains.id[k])] = value(by_slot[k]);
}

}  // namespace shearcell
