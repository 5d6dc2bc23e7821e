#pragma once
// A scene resolved from its config: the grain count, the cell, the contact law and the step, all in
// the engine's units (mean diameter d, density rho, imposed normal stress P), plus the factors that
// turn them back into the user's units.
#include <cstdint>

#include "src/config/scene_config.h"
#include "src/engine/simulation.h"

namespace shearcell {

struct UserUnits {
  double length = 1;  ///< d
  double time = 1;    ///< t_i = d sqrt(rho / P)
  double stress = 1;  ///< P
  double velocity() const { return length / time; }
};

struct Scene {
  SceneConfig config;
  UserUnits units;
  std::int64_t grain_count = 0;
  double length = 0, height = 0;  ///< target cell, in d (pressure control adapts H)
  double shear_rate = 0;          ///< gamma_dot t_i
  double shortest_contact = 0;    ///< t_c of the smallest pair, in t_i
  SimulationParameters simulation;
  std::int64_t observable_steps = 0;  ///< steps between observable rows
  std::int64_t msd_steps = 0;         ///< steps between MSD samples (about one contact duration)
};

/// Resolves and checks a validated config; throws InputError for scenes the engine refuses (a cell
/// too small for the neighbour stencil, a step too long for the stiffest pair...).
Scene resolve_scene(const SceneConfig& config);

}  // namespace shearcell
