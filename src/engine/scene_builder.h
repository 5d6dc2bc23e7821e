#pragma once
// Setting up grains: sizes, masses, random non-overlapping placement.
#include <cstdint>
#include <random>
#include <span>

#include "kernels/contact_law.h"
#include "src/core/grains.h"

namespace shearcell {

/// Contact parameters in units of P: k_n = stiffness, k_t = ratio k_n, zeta from e (clipped law).
ContactParameters make_contact_parameters(double stiffness, double restitution, double friction,
                                          double tangential_ratio);

/// Sizes the arrays for n grains and sets grain k's diameter, mass rho pi d^2 / 4 and moment of
/// inertia m d^2 / 8 (density rho = 1 inside); positions and velocities are zero, id = slot.
void make_grains(Grains& grains, std::span<const double> diameters, bool rotation);

/// Diameters uniform in [1 - p, 1 + p], drawn in order from the generator.
std::vector<double> draw_diameters(std::int64_t count, double polydispersity, std::mt19937_64& rng);

/// Random sequential placement without overlap in [0, L) x [0, H) (a cell grid keeps it linear);
/// grains are placed largest first. Throws RunError when the packing is too high to place.
void place_randomly(Grains& grains, double length, double height, std::mt19937_64& rng);

}  // namespace shearcell
