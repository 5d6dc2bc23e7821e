#pragma once
// Contact arithmetic as stateless inline functions, in the manner of LAMMPS's gran_sub_mod kernels:
// the scalar reference, the SIMD pair loop and the OpenMP path all evaluate these same expressions.
//
// Conventions (docs/physics.md, "Contact law"): n is the unit vector from i to j,
// overlap = R_i + R_j - |r_ij|, v_n = (v_j - v_i) . n is negative while the grains approach. The
// tangent is t = (-n_y, n_x) and xi is the tangential spring: the displacement of j's contact point
// relative to i's, along t.
// A 2D tangential spring is a scalar along the current tangent, so it turns with the contact and
// needs no explicit projection.
#include <cmath>

namespace shearcell {

/// Linear spring plus dashpot, clipped at zero: no attraction. Returns F_n >= 0, the magnitude of
/// the repulsion pushing j along +n and i along -n.
template <class Real>
inline Real normal_force(Real stiffness, Real damping, Real overlap, Real normal_velocity) {
  const Real f = stiffness * overlap - damping * normal_velocity;
  return f > Real(0) ? f : Real(0);
}

/// Relative tangential velocity of j's contact point with respect to i's, along t:
/// (v_j - v_i) . t - (omega_i R_i + omega_j R_j).
template <class Real>
inline Real tangential_velocity(Real dvx, Real dvy, Real nx, Real ny, Real omega_i, Real radius_i,
                                Real omega_j, Real radius_j) {
  return -dvx * ny + dvy * nx - (omega_i * radius_i + omega_j * radius_j);
}

/// Advances the tangential spring by v_t dt and applies the Coulomb cap |F_t| <= mu F_n, rescaling
/// the spring so k_t |xi| = mu F_n when it slides. Returns F_t, the tangential force on j along t
/// (the force on i is -F_t along t); `spring` is updated in place.
template <class Real>
inline Real tangential_force(Real tangential_stiffness, Real friction, Real normal_force_magnitude,
                             Real tangential_velocity_value, Real dt, Real& spring) {
  const Real trial_spring = spring + tangential_velocity_value * dt;
  const Real trial_force = -tangential_stiffness * trial_spring;
  const Real limit = friction * normal_force_magnitude;
  const bool slides = std::fabs(trial_force) > limit;
  const Real force = slides ? std::copysign(limit, trial_force) : trial_force;
  spring = slides ? -force / tangential_stiffness : trial_spring;
  return force;
}

/// Dashpot coefficient eta_n = 2 zeta sqrt(m_eff k_n) for one pair: e is then the same for every
/// pair of sizes, since zeta depends on e alone.
inline double pair_damping(double damping_ratio, double stiffness, double mass_i, double mass_j) {
  const double effective_mass = mass_i * mass_j / (mass_i + mass_j);
  return 2.0 * damping_ratio * std::sqrt(effective_mass * stiffness);
}

/// The contact-law parameters every pair shares (units of d, rho, P).
struct ContactParameters {
  double normal_stiffness = 1000.0;     ///< k_n / P
  double tangential_stiffness = 500.0;  ///< k_t / P
  double friction = 0.5;                ///< mu
  double damping_ratio = 0.0;           ///< zeta, solved so that the clipped law restitutes e
};

}  // namespace shearcell
