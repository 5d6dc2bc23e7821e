#include "src/engine/run_file_units.h"

#include <cmath>
#include <string>

#include "src/core/shortest_text.h"

namespace shearcell {

// A value v in the config's units is v L^-length T^-time S^-stress in the scene's scales.
std::string unit_string(const UserUnits& u, int length, int time, int stress) {
  const double factor =
      std::pow(u.length, -length) * std::pow(u.time, -time) * std::pow(u.stress, -stress);
  std::string text = factor == 1.0 ? "" : shortest_text(factor);
  const auto add = [&](const char* symbol, int power) {
    if (power == 0) return;
    if (!text.empty()) text += ' ';
    text += symbol;
    if (power != 1) text += std::to_string(power);
  };
  add("d", length);
  add("t_i", time);
  add("P", stress);
  return text;
}

io::RunUnits run_file_units(const UserUnits& u) {
  io::RunUnits units;
  units.system =
      "shearcell: d the mean grain diameter, t_i = d sqrt(rho/P) the inertial time, P the "
      "imposed normal stress (rho the 2D density)";
  units.length = unit_string(u, 1, 0, 0);
  units.time = unit_string(u, 0, 1, 0);
  units.velocity = unit_string(u, 1, -1, 0);
  units.angular_velocity = unit_string(u, 0, -1, 0);
  units.observables = {{"cell_height", units.length},
                       {"offset", units.length},
                       {"frame_displacement_y", units.length},
                       {"stress", unit_string(u, 0, 0, 1)},
                       // Per grain and unit thickness: P d^2.
                       {"kinetic_energy", unit_string(u, 2, 0, 1)}};
  return units;
}

}  // namespace shearcell
