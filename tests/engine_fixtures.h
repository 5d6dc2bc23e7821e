#pragma once
// Small hand-made scenes for the engine tests.
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "src/engine/contact_model.h"
#include "src/engine/scene_builder.h"
#include "src/engine/simulation.h"

namespace shearcell::testing {

struct GrainSpec {
  double x, y, diameter, vx = 0, vy = 0, omega = 0;
};

inline SimulationParameters default_parameters(bool friction, double timestep_fraction = 0.02) {
  SimulationParameters p;
  p.law = make_contact_parameters(1000.0, 0.5, friction ? 0.5 : 0.0, 0.5);
  p.friction = friction;
  const double m = std::numbers::pi * 0.64 / 4.0;
  p.dt = timestep_fraction * contact_durations(0.5 * m, 1000.0, p.law.damping_ratio).half_period;
  p.sample_interval = 1;
  return p;
}

/// A simulation holding exactly these grains (slot k = id k before the first sort) in `box`.
inline void set_up(Simulation& sim, const std::vector<GrainSpec>& grains, const LeesEdwardsBox& box,
                   const SimulationParameters& p) {
  std::vector<double> d;
  for (const auto& g : grains) d.push_back(g.diameter);
  make_grains(sim.grains, d, p.friction);
  for (std::size_t k = 0; k < grains.size(); ++k) {
    sim.grains.x[k] = grains[k].x;
    sim.grains.y[k] = grains[k].y;
    sim.grains.vx[k] = grains[k].vx;
    sim.grains.vy[k] = grains[k].vy;
    if (p.friction) sim.grains.omega[k] = grains[k].omega;
  }
  sim.box = box;
  sim.set_parameters(p);
  sim.prime();
}

/// Slot of the grain with this id.
inline std::size_t slot_of(const Simulation& sim, std::int64_t id) {
  for (std::size_t k = 0; k < sim.grains.size(); ++k)
    if (sim.grains.id[k] == id) return k;
  return sim.grains.size();
}

/// Per-pair force record keyed by (smaller id, larger id): force on the larger-id grain.
struct PairRecord {
  double fx, fy, ft, spring;
};
inline std::map<std::pair<std::int64_t, std::int64_t>, PairRecord> pair_records(
    const Simulation& sim) {
  std::map<std::pair<std::int64_t, std::int64_t>, PairRecord> out;
  const auto& l = sim.list;
  for (std::size_t p = 0; p < l.pairs(); ++p) {
    const std::int64_t a = sim.grains.id[l.pair_i[p]], b = sim.grains.id[l.pair_j[p]];
    const double sign = a < b ? 1.0 : -1.0;  // the force is stored on pair_j
    const bool friction = !l.ft.empty();
    out[{std::min(a, b), std::max(a, b)}] = {
        sign * l.fx[p], sign * l.fy[p], friction ? l.ft[p] : 0.0, friction ? l.spring[p] : 0.0};
  }
  return out;
}

/// A dense random packing: grains placed at low packing, then compressed isotropically to
/// `packing` with damping, in a cell of the given shape.
inline void dense_packing(Simulation& sim, std::int64_t n, double aspect, double packing,
                          bool friction, std::uint64_t seed, double shear_rate = 0.0,
                          double polydispersity = 0.2) {
  std::mt19937_64 rng(seed);
  const std::vector<double> d = draw_diameters(n, polydispersity, rng);
  make_grains(sim.grains, d, friction);
  double area = 0;
  for (double v : d) area += std::numbers::pi * v * v / 4.0;
  const double height = std::sqrt(area / 0.4 / aspect);
  sim.box = {aspect * height, height, 0.0, 0.0};
  place_randomly(sim.grains, sim.box.length, sim.box.height, rng);
  SimulationParameters p = default_parameters(friction);
  // The step follows the smallest pair of this size range.
  const double m_min = std::numbers::pi * (1 - polydispersity) * (1 - polydispersity) / 4.0;
  p.dt = 0.02 * contact_durations(0.5 * m_min, 1000.0, p.law.damping_ratio).half_period;
  p.sample_interval = 5;
  p.target_packing = packing;
  p.compression_rate = 0.05;
  sim.set_parameters(p);
  sim.control = CellControl::IsotropicCompression;
  sim.velocity_decay_time = 0.5;
  sim.prime();
  while (sim.packing_fraction() < packing * (1 - 1e-12)) sim.advance();
  for (int k = 0; k < 500; ++k) sim.advance();
  sim.control = CellControl::Fixed;
  sim.velocity_decay_time = 0;
  sim.box.shear_rate = shear_rate;
  sim.sync_velocity_estimates();  // vy_est and omega_est are kept as the steps left them
  for (std::size_t k = 0; k < sim.grains.size(); ++k) {
    sim.grains.vx[k] += streaming_velocity(sim.box, sim.grains.y[k]);
    sim.grains.vx_est[k] = sim.grains.vx[k];
  }
  sim.recompute_forces();
}

}  // namespace shearcell::testing
