#pragma once
// The engine's arrays as the kernels' argument records: one place that says which grain and pair
// arrays each pass reads and writes, for the step itself, the benchmarks and the kernel tests.
// Call after any resize of the arrays involved (the records hold raw pointers).
#include "kernels/integrate.h"
#include "kernels/pair_loop.h"
#include "kernels/segment_sums.h"
#include "src/core/grains.h"
#include "src/engine/neighbor_list.h"

namespace shearcell {

/// The pair pass's inputs: grains at v~, the list, and the grain view the grain pass left.
inline PairForceInput pair_force_input(const Grains& g, const NeighborList& l) {
  PairForceInput in{g.x.data(),      g.y.data(),         g.vx_est.data(),
                    g.vy_est.data(), g.omega_est.data(), g.radius.data(),
                    l.pair_i.data(), l.pair_j.data(),    l.damping.data()};
  in.view = l.grain_view.data();
  in.contact_distance = l.contact_distance.empty() ? nullptr : l.contact_distance.data();
  return in;
}

/// The springs the pair pass updates, and the per-pair forces when the list stores them (null
/// otherwise: the pass then keeps them only in its ring buffers).
inline PairForceOutput pair_force_output(NeighborList& l) {
  const bool stored = l.stores_pair_forces();
  return {stored ? l.fx.data() : nullptr, stored ? l.fy.data() : nullptr,
          stored && !l.ft.empty() ? l.ft.data() : nullptr, l.spring.data()};
}

/// The per-grain segment sums and far records the pair pass writes.
inline SegmentSums segment_sums(NeighborList& l) {
  return {l.near_fx.data(),   l.near_fy.data(),   l.near_ft.data(),
          l.far_force.data(), l.far_start.data(), l.pair_slot.data()};
}

/// The grain pass's inputs: the segment sums (which a frictional pass completes in place), the far
/// pairs and the grains' constants.
inline GrainPassInput grain_pass_input(const Grains& g, NeighborList& l) {
  return {l.near_fx.data(),   l.near_fy.data(),  l.near_ft.data(),    l.far_force.data(),
          l.far_grain.data(), l.far_slot.data(), l.far_grain.size(),  g.radius.data(),
          g.mass.data(),      g.inv_mass.data(), g.inv_inertia.data()};
}

/// The grain state the grain pass advances, and the grain view it writes for the next pair pass
/// (with the velocity estimates, which it writes nowhere else:
/// Simulation::sync_velocity_estimates).
inline GrainPassState grain_pass_state(Grains& g, NeighborList& l) {
  return {g.x.data(),         g.y.data(),       g.vx.data(),      g.vy.data(),
          g.omega.data(),     g.skin_ux.data(), g.skin_uy.data(), g.displacement_y.data(),
          l.grain_view.data()};
}

}  // namespace shearcell
