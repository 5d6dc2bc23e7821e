#include "src/engine/contact_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace shearcell {
namespace {

struct ClippedContact {
  double phase;               // w_d t* at which the force vanishes
  double restitution;         // -x'(t*) / v0
  double overlap_over_v0_wd;  // x(t*) w_d / v0
};

// Time in units of 1 / w_d for the underdamped law, of 1 / w0 for the overdamped one.
ClippedContact clipped_contact(double zeta) {
  if (zeta >= 1.0) {
    // Overdamped: x = (exp(r+ t) - exp(r- t)) / (2 q) with r = -zeta +/- q, q = sqrt(zeta^2 - 1)
    // (critical damping as the limit q -> 0, taken at a tiny q). The force x + 2 zeta x' vanishes
    // at exp(2 q t*) = (1 + 2 zeta r-) / (1 + 2 zeta r+).
    const double q = std::max(std::sqrt(zeta * zeta - 1.0), 1e-6);
    const double rp = -zeta + q, rm = -zeta - q;
    const double t = std::log((1.0 + 2.0 * zeta * rm) / (1.0 + 2.0 * zeta * rp)) / (2.0 * q);
    const double x = (std::exp(rp * t) - std::exp(rm * t)) / (2.0 * q);
    const double v = (rp * std::exp(rp * t) - rm * std::exp(rm * t)) / (2.0 * q);
    return {t, -v, x};
  }
  const double s = std::sqrt(1.0 - zeta * zeta);
  const double phase = std::numbers::pi - std::atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta);
  const double decay = std::exp(-zeta * phase / s);
  const double restitution = -decay * (std::cos(phase) - zeta / s * std::sin(phase));
  return {phase, restitution, decay * std::sin(phase)};
}

}  // namespace

double clipped_restitution(double damping_ratio) {
  return clipped_contact(damping_ratio).restitution;
}

double damping_ratio_for_restitution(double restitution) {
  if (restitution >= 1.0) return 0.0;
  double lo = 0.0, hi = 1.0;  // restitution falls monotonically from 1 as zeta grows
  while (clipped_restitution(hi) > restitution && hi < 1e6) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-16; ++it) {
    const double mid = 0.5 * (lo + hi);
    (clipped_restitution(mid) > restitution ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

ContactDurations contact_durations(double effective_mass, double stiffness, double damping_ratio) {
  const double w0 = std::sqrt(stiffness / effective_mass);
  const ClippedContact c = clipped_contact(damping_ratio);
  // Overdamped contacts have no half period: their force duration stands in for it.
  const double w = damping_ratio < 1.0 ? w0 * std::sqrt(1.0 - damping_ratio * damping_ratio) : w0;
  const double force = c.phase / w;
  // After t* the grains fly apart at e v0 with the overlap x(t*) still to close.
  const double overlap = force + c.overlap_over_v0_wd / (w * c.restitution);
  return {damping_ratio < 1.0 ? std::numbers::pi / w : force, force, overlap};
}

}  // namespace shearcell
