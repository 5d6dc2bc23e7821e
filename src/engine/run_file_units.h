#pragma once
// The H5MD unit strings of run.h5. The file holds the config's units (lengths in the unit in which
// grains.diameter is given, ...); the strings express them in the scene's own scales, the symbols
// of /h5md/modules/units@system: d the mean diameter, t_i = d sqrt(rho / P) the inertial time, P
// the imposed normal stress. With the defaults (diameter, density and pressure 1) the two
// coincide and a length's unit is "d"; otherwise a leading factor converts ("0.5 d" when d = 2).
#include <string>

#include "src/engine/scene.h"
#include "src/io/h5md_writer.h"

namespace shearcell {

/// The unit string of a quantity of dimension d^length t_i^time P^stress held in the config's
/// units ("d2" for an MSD with the defaults).
std::string unit_string(const UserUnits& units, int length, int time, int stress);

io::RunUnits run_file_units(const UserUnits& units);

}  // namespace shearcell
