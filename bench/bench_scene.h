#pragma once
// Benchmark configurations built by the engine itself: the LAMMPS reference scene's grains
// (diameters uniform in [0.8, 1.2], k_n = 1000, k_t = 500, mu = 0.5, e = 0.5, dt = 0.0013, skin
// 0.2) compressed to packing 0.82 and sheared briefly at gamma_dot = 0.01, so the kernels see a
// realistic contact network: loaded springs, ~1.8 contacts per grain, pairs straddling the
// Lees–Edwards boundary at a non-zero offset.
//
// Set-up is kept short (placement at packing 0.5, a fast damped compression, relaxation, a few
// hundred shear steps: about 2,500 steps); each configuration is built once per process and
// copied into every benchmark using it.
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <random>
#include <tuple>
#include <vector>

#include "src/engine/contact_model.h"
#include "src/engine/scene_builder.h"
#include "src/engine/simulation.h"

namespace shearcell::bench {

/// The reference scene's parameters (configs/lammps_constant_volume.toml resolved by hand).
inline SimulationParameters reference_parameters(bool friction, Precision precision) {
  SimulationParameters p;
  p.law = make_contact_parameters(1000.0, 0.5, friction ? 0.5 : 0.0, 0.5);
  p.friction = friction;
  p.precision = precision;
  p.dt = 0.0013;
  p.skin = 0.2;
  p.sort_interval = 10;
  p.sample_interval = 4;  // as the run driver derives from run.timestep = 0.0255
  p.compression_rate = 0.2;
  p.target_packing = 0.82;
  p.store_pair_forces = false;  // as a run: the pair pass keeps forces in cache only
  return p;
}

/// A dense sheared packing of n grains (see the file comment), ready to advance.
inline Simulation build_packing(std::int64_t n, bool friction, std::uint64_t seed) {
  Simulation sim;
  std::mt19937_64 rng(seed);
  const std::vector<double> d = draw_diameters(n, 0.2, rng);
  make_grains(sim.grains, d, friction);
  double area = 0;
  for (double v : d) area += std::numbers::pi * v * v / 4.0;
  const double side = std::sqrt(area / 0.5);
  sim.box = {side, side, 0.0, 0.0};
  place_randomly(sim.grains, side, side, rng);
  sim.set_parameters(reference_parameters(friction, Precision::Double));
  sim.control = CellControl::IsotropicCompression;
  sim.velocity_decay_time = 0.5;
  sim.prime();
  while (sim.packing_fraction() < 0.82 * (1 - 1e-12)) sim.advance();
  // Let the fast compression's rattling decay (2 t_i, strongly damped), so that the list is
  // rebuilt about as rarely as in the run (a few hundred steps apart), not as in a hot gas.
  sim.velocity_decay_time = 0.1;
  for (int k = 0; k < 1500; ++k) sim.advance();
  sim.control = CellControl::Fixed;
  sim.velocity_decay_time = 0;
  sim.box.shear_rate = 0.01;
  sim.sync_velocity_estimates();
  Grains& g = sim.grains;
  for (std::size_t k = 0; k < g.size(); ++k) {
    g.vx[k] = g.vx_est[k] = streaming_velocity(sim.box, g.y[k]);
    g.vy[k] = g.vy_est[k] = 0.0;
    if (friction) g.omega[k] = g.omega_est[k] = -0.005;
  }
  sim.recompute_forces();
  // Enough shear to load the springs and to move the offset well away from zero.
  for (int k = 0; k < 400; ++k) sim.advance();
  return sim;
}

/// The packing of n grains for this law and precision, built on first use.
inline const Simulation& packing(std::int64_t n, bool friction, Precision precision) {
  static std::map<std::tuple<std::int64_t, bool, Precision>, Simulation> cache;
  const auto key = std::make_tuple(n, friction, precision);
  auto it = cache.find(key);
  if (it == cache.end()) {
    const auto base = std::make_tuple(n, friction, Precision::Double);
    auto b = cache.find(base);
    if (b == cache.end()) b = cache.emplace(base, build_packing(n, friction, 1)).first;
    if (precision == Precision::Double) return b->second;
    Simulation mixed = b->second;
    // The packing's last step left its velocity estimates in the grain view.
    mixed.sync_velocity_estimates();
    mixed.set_parameters(reference_parameters(friction, precision));
    mixed.recompute_forces();
    it = cache.emplace(key, std::move(mixed)).first;
  }
  return it->second;
}

/// Pairs of the list whose grains overlap (contacts).
inline std::int64_t touching_pairs(const Simulation& sim) {
  const Grains& g = sim.grains;
  const NeighborList& l = sim.list;
  std::int64_t count = 0;
  for (std::size_t p = 0; p < l.pairs(); ++p) {
    const std::int32_t i = l.pair_i[p], j = l.pair_j[p];
    const PairSeparation s = separation(sim.box, g.x[i], g.y[i], g.x[j], g.y[j]);
    const double reach = g.radius[i] + g.radius[j];
    count += s.dx * s.dx + s.dy * s.dy < reach * reach ? 1 : 0;
  }
  return count;
}

}  // namespace shearcell::bench
