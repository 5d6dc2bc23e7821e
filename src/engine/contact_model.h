#pragma once
// The contact model's derived constants: the damping ratio that honours the requested restitution
// with the force clipped at zero, and the contact durations that set the time step.
namespace shearcell {

/// Restitution of the linear spring-dashpot whose force is clipped at zero (no attraction), for
/// damping ratio zeta >= 0 (overdamped beyond 1). Analytic: the force k x + eta x' vanishes at w_d
/// t* = pi - phi, phi = atan2(2 zeta s, 1 - 2 zeta^2), s = sqrt(1 - zeta^2), before the overlap
/// closes; the grains then separate at the velocity they have at t*.
double clipped_restitution(double damping_ratio);

/// The damping ratio whose clipped law restitutes e (bisection on clipped_restitution, monotone).
double damping_ratio_for_restitution(double restitution);

/// Durations of a head-on contact of effective mass m_eff, in the same time unit as
/// sqrt(m_eff / k_n).
struct ContactDurations {
  double half_period;  ///< pi / w_d: the unclipped contact duration, which sets the time step
                       ///< (overdamped laws: the force duration)
  double force;        ///< until the clipped force vanishes
  double overlap;      ///< until the overlap closes (force duration + free separation)
};
ContactDurations contact_durations(double effective_mass, double stiffness, double damping_ratio);

}  // namespace shearcell
