#pragma once
// Contact laws as evaluator types, after HOOMD-blue's EvaluatorPair*: the pair loop (pair_loop.h)
// is templated on a law, builds one Evaluator per pair from what it knows of the pair
// (ContactPair) and the law's per-call Parameters, and calls evaluate() for the pair's force. The
// evaluators are made of the stateless functions of contact_law.h, so the scalar reference, the
// SIMD loop and every thread split evaluate the same expressions.
//
// A law is one struct with
//   - `static constexpr bool kFriction`: whether the loop loads spins and radii and carries a
//     tangential spring and force per pair (and the grain pass integrates rotation);
//   - `template <class Real> struct Parameters`, constructible from (ContactParameters, dt);
//   - `template <class Real> struct Evaluator`, constructible from (ContactPair<Real>,
//     Parameters<Real>), with `ContactForce<Real> evaluate(Real& spring) const`.
// evaluate() runs inside the loop's `omp simd` body, for every lane of a padded block: it must be
// branch-free arithmetic (selects, no early return), and its forces (and spring) are multiplied by
// ContactPair::touching, which is 0 for a pair not in contact and for padding.
#include "kernels/contact_law.h"

namespace shearcell {

/// One pair as the pair loop presents it to a law, in the law's precision Real.
template <class Real>
struct ContactPair {
  Real nx, ny;    ///< unit normal from i to j
  Real overlap;   ///< R_i + R_j - |r_ij|; exactly 0 for a pair not touching
  Real dvx, dvy;  ///< v_j - v_i, j's Lees–Edwards image velocity included
  Real damping;   ///< eta_n of the pair
  Real touching;  ///< 1 for a pair in contact, 0 for one that is not (or a placeholder)
  /// Spins and radii: laws with kFriction only (zeros for the others: the loop loads none).
  Real omega_i, radius_i, omega_j, radius_j;
};

/// A law's force on j: `normal` along n (>= 0 for a repulsive law) and `tangential` along
/// t = (-n_y, n_x); the force on i is the opposite.
template <class Real>
struct ContactForce {
  Real normal;
  Real tangential;
};

/// Linear spring-dashpot normal force, clipped at zero (no attraction); no friction, no rotation.
struct FrictionlessLaw {
  static constexpr bool kFriction = false;

  template <class Real>
  struct Parameters {
    Real normal_stiffness;
    Parameters(const ContactParameters& law, double /*dt*/)
        : normal_stiffness(Real(law.normal_stiffness)) {}
  };

  template <class Real>
  struct Evaluator {
    ContactPair<Real> pair;
    Parameters<Real> parameters;
    Evaluator(const ContactPair<Real>& p, const Parameters<Real>& c) : pair(p), parameters(c) {}

    /// The spring is left alone: this law has none.
    ContactForce<Real> evaluate(Real& /*spring*/) const {
      const Real vn = pair.dvx * pair.nx + pair.dvy * pair.ny;
      const Real fn =
          normal_force(parameters.normal_stiffness, pair.damping, pair.overlap, vn) * pair.touching;
      return {fn, Real(0)};
    }
  };
};

/// The frictionless law's normal force, plus a tangential spring along the current tangent,
/// advanced by the contact points' relative velocity and capped at mu F_n (Coulomb).
struct FrictionalLaw {
  static constexpr bool kFriction = true;

  template <class Real>
  struct Parameters {
    Real normal_stiffness, tangential_stiffness, friction, dt;
    Parameters(const ContactParameters& law, double step)
        : normal_stiffness(Real(law.normal_stiffness)),
          tangential_stiffness(Real(law.tangential_stiffness)),
          friction(Real(law.friction)),
          dt(Real(step)) {}
  };

  template <class Real>
  struct Evaluator {
    ContactPair<Real> pair;
    Parameters<Real> parameters;
    Evaluator(const ContactPair<Real>& p, const Parameters<Real>& c) : pair(p), parameters(c) {}

    /// `spring` (xi) is advanced in place; a pair that is not touching forgets it, so that a new
    /// contact starts unloaded.
    ContactForce<Real> evaluate(Real& spring) const {
      const Real vn = pair.dvx * pair.nx + pair.dvy * pair.ny;
      const Real fn =
          normal_force(parameters.normal_stiffness, pair.damping, pair.overlap, vn) * pair.touching;
      const Real vt = tangential_velocity(pair.dvx, pair.dvy, pair.nx, pair.ny, pair.omega_i,
                                          pair.radius_i, pair.omega_j, pair.radius_j);
      Real ft = tangential_force(parameters.tangential_stiffness, parameters.friction, fn, vt,
                                 parameters.dt, spring);
      spring *= pair.touching;
      ft *= pair.touching;
      return {fn, ft};
    }
  };
};

}  // namespace shearcell
