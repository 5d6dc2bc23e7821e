#pragma once
// The one generic pair loop, templated on a tiny contact-law type (as HOOMD-blue's evaluators): the
// frictional and frictionless kernels, the double and mixed-precision kernels and the stress
// sampling variant are instantiations of this one body.
//
// Phase one of the two-phase force evaluation: every listed pair writes its own force into per-pair
// arrays (no write conflicts, so any split of [begin, end) over threads is race-free and the result
// is independent of the split). Phase two (integrate.h) sums them per grain in a fixed order, which
// makes the trajectory bit-identical for any thread count.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kernels/contact_law.h"
#include "kernels/lees_edwards.h"

namespace shearcell {

struct PairForceInput {
  const double* __restrict x;
  const double* __restrict y;
  const double* __restrict vx;
  const double* __restrict vy;
  const double* __restrict omega;   ///< unused by frictionless laws
  const double* __restrict radius;
  const std::int32_t* __restrict pair_i;
  const std::int32_t* __restrict pair_j;
  const double* __restrict damping;  ///< eta_n per pair
};

struct PairForceOutput {
  double* __restrict fx;      ///< force on j (its opposite acts on i)
  double* __restrict fy;
  double* __restrict ft;      ///< tangential force on j along t (frictional laws only)
  double* __restrict spring;  ///< tangential spring xi, updated in place (frictional laws only)
};

/// Contact sums of one sampled step: the contact part of sum f (x) l, with f the force on i from j
/// and l = r_i - r_j (compression positive), and the number of touching pairs (overlap > 0).
struct PairSums {
  double virial_xx = 0, virial_xy = 0, virial_yx = 0, virial_yy = 0;
  std::int64_t contacts = 0;
  PairSums& operator+=(const PairSums& o) {
    virial_xx += o.virial_xx;
    virial_xy += o.virial_xy;
    virial_yx += o.virial_yx;
    virial_yy += o.virial_yy;
    contacts += o.contacts;
    return *this;
  }
};

/// Forces of pairs [begin, end). Real is the arithmetic precision after the separation (which is
/// always formed in double from double positions); kSample adds the stress sums.
template <class Law, class Real, bool kSample>
PairSums compute_pair_forces(const LeesEdwardsBox& box, const ContactParameters& law, double dt,
                             const PairForceInput& in, const PairForceOutput& out,
                             std::size_t begin, std::size_t end) {
  double vxx = 0, vxy = 0, vyx = 0, vyy = 0;
  std::int64_t contacts = 0;
  const Real kn = Real(law.normal_stiffness);
  const Real kt = Real(law.tangential_stiffness);
  const Real mu = Real(law.friction);
  const Real dt_r = Real(dt);
#pragma omp simd reduction(+ : vxx, vxy, vyx, vyy, contacts)
  for (std::size_t p = begin; p < end; ++p) {
    const std::int32_t i = in.pair_i[p];
    const std::int32_t j = in.pair_j[p];
    const PairSeparation s = separation(box, in.x[i], in.y[i], in.x[j], in.y[j]);
    double dvx_d, dvy_d;
    relative_velocity(box, s.image, in.vx[i], in.vy[i], in.vx[j], in.vy[j], dvx_d, dvy_d);
    const Real dx = Real(s.dx), dy = Real(s.dy), dvx = Real(dvx_d), dvy = Real(dvy_d);
    const Real contact_distance = Real(in.radius[i] + in.radius[j]);
    const Real r2 = dx * dx + dy * dy;
    const bool touching = r2 < contact_distance * contact_distance;
    // Far pairs evaluate at a safe distance and are masked out, so the loop has no branch.
    const Real r = std::sqrt(touching ? r2 : contact_distance * contact_distance);
    const Real inv_r = Real(1) / r;
    const Real nx = dx * inv_r, ny = dy * inv_r;
    const Real overlap = touching ? contact_distance - r : Real(0);
    const Real vn = dvx * nx + dvy * ny;
    const Real fn = touching ? normal_force(kn, Real(in.damping[p]), overlap, vn) : Real(0);
    Real fx = fn * nx, fy = fn * ny;
    if constexpr (Law::kFriction) {
      const Real ri = Real(in.radius[i]), rj = Real(in.radius[j]);
      const Real vt =
          tangential_velocity(dvx, dvy, nx, ny, Real(in.omega[i]), ri, Real(in.omega[j]), rj);
      Real spring = Real(out.spring[p]);
      Real ft = tangential_force(kt, mu, fn, vt, dt_r, spring);
      // A pair that is not touching forgets its history: a new contact starts unloaded.
      spring = touching ? spring : Real(0);
      ft = touching ? ft : Real(0);
      out.spring[p] = double(spring);
      out.ft[p] = double(ft);
      fx -= ft * ny;
      fy += ft * nx;
    }
    out.fx[p] = double(fx);
    out.fy[p] = double(fy);
    if constexpr (kSample) {
      // f on i from j is -F; l = r_i - r_j = -(dx, dy): f_a l_b = F_a d_b.
      vxx += double(fx) * s.dx;
      vxy += double(fx) * s.dy;
      vyx += double(fy) * s.dx;
      vyy += double(fy) * s.dy;
      contacts += touching ? 1 : 0;
    }
  }
  PairSums sums;
  if constexpr (kSample) {
    sums.virial_xx = vxx;
    sums.virial_xy = vxy;
    sums.virial_yx = vyx;
    sums.virial_yy = vyy;
    sums.contacts = contacts;
  }
  return sums;
}

}  // namespace shearcell
