#pragma once
// Phase two of the force evaluation fused with the integrator: one pass over grains sums each
// grain's pair forces in a fixed order, completes the previous step's velocity (v(n), used for
// sampled kinetic stress), kicks to v(n + 1/2), drifts, applies the affine cell deformation of the
// servo, brings grains back into the Lees–Edwards cell and accumulates the displacements the skin
// test and the MSD need. One read and one write of every grain array per step.
//
// Scheme (velocity Verlet in leapfrog form, ARCHITECTURE.md): the state between steps is x(n),
// v(n - 1/2) and the pair forces F(n) = F(x(n), v(n - 1/2)).
//   v(n)       = v(n - 1/2) + dt/2 a(n)            (sampled steps only; not stored)
//   v(n + 1/2) = v(n - 1/2) + dt a(n)
//   x(n + 1)   = (x(n) + dt v(n + 1/2)) scaled by the cell deformation, wrapped into the cell
//   v~(n + 1)  = v(n + 1/2) + dt/2 a(n)             (the velocity the next pair pass sees)
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kernels/lees_edwards.h"

namespace shearcell {

struct GrainPassInput {
  // Pair forces and the two halves of each grain's pair list.
  const double* __restrict pair_fx;
  const double* __restrict pair_fy;
  const double* __restrict pair_ft;         ///< frictional only
  const std::int64_t* __restrict row_start;  ///< pairs [row_start[g], row_start[g+1]) have i = g
  const std::int64_t* __restrict col_start;  ///< col_pairs[col_start[g] .. col_start[g+1]) have j = g
  const std::int64_t* __restrict col_pairs;
  const double* __restrict radius;
  const double* __restrict mass;
  const double* __restrict inv_mass;
  const double* __restrict inv_inertia;      ///< frictional only
};

struct GrainPassState {
  double* __restrict x;
  double* __restrict y;
  double* __restrict vx;
  double* __restrict vy;
  double* __restrict omega;          ///< frictional only
  double* __restrict vx_est;         ///< v(n + 1) estimate for the next pair pass
  double* __restrict vy_est;
  double* __restrict omega_est;      ///< frictional only
  double* __restrict skin_ux;        ///< non-affine displacement since the list was built
  double* __restrict skin_uy;
  double* __restrict displacement_y; ///< each grain's own accumulated y motion (for the MSD)
};

struct GrainPassControl {
  LeesEdwardsBox box_before;  ///< the cell during this step (offset and H at time n)
  LeesEdwardsBox box_after;   ///< the cell at n + 1: offset advanced, H deformed by the servo
  double dt = 0;
  double scale_x = 1.0;       ///< affine deformation of positions (isotropic compression only)
  double scale_y = 1.0;       ///< H(n+1) / H(n)
  double velocity_decay = 1.0;  ///< exp(-dt / tau) viscous damping during preparation, else 1
};

/// Sums of one sampled step over grains, with v(n) at x(n): kinetic stress of the fluctuating
/// velocity v' = v - gamma_dot (y - H/2) e_x, kinetic energy, and sum |v'|^2 (for delta v).
struct GrainSums {
  double kinetic_xx = 0, kinetic_xy = 0, kinetic_yy = 0;
  double kinetic_energy = 0;
  double fluctuation_sq = 0;
  double max_skin_displacement_sq = 0;
  std::int64_t crossings = 0;
};

template <bool kFriction, bool kSample>
GrainSums integrate_grains(const GrainPassControl& c, const GrainPassInput& in,
                           const GrainPassState& s, std::size_t begin, std::size_t end) {
  double kxx = 0, kxy = 0, kyy = 0, ke = 0, fl2 = 0, max_u2 = 0;
  std::int64_t crossings = 0;
  const double dt = c.dt, half_dt = 0.5 * c.dt;
  const double shear_rate = c.box_before.shear_rate;
  const double mid_height = 0.5 * c.box_before.height;
#pragma omp simd reduction(+ : kxx, kxy, kyy, ke, fl2, crossings) reduction(max : max_u2)
  for (std::size_t g = begin; g < end; ++g) {
    double fx = 0, fy = 0, ft = 0;
    for (std::int64_t p = in.row_start[g]; p < in.row_start[g + 1]; ++p) {
      fx -= in.pair_fx[p];
      fy -= in.pair_fy[p];
      if constexpr (kFriction) ft += in.pair_ft[p];
    }
    for (std::int64_t q = in.col_start[g]; q < in.col_start[g + 1]; ++q) {
      const std::int64_t p = in.col_pairs[q];
      fx += in.pair_fx[p];
      fy += in.pair_fy[p];
      if constexpr (kFriction) ft += in.pair_ft[p];
    }
    const double ax = fx * in.inv_mass[g], ay = fy * in.inv_mass[g];
    double vx = s.vx[g], vy = s.vy[g];
    const double y0 = s.y[g];
    double alpha = 0;
    if constexpr (kFriction) alpha = -in.radius[g] * ft * in.inv_inertia[g];
    if constexpr (kSample) {
      const double vfx = vx + half_dt * ax - shear_rate * (y0 - mid_height);
      const double vfy = vy + half_dt * ay;
      const double m = in.mass[g];
      kxx += m * vfx * vfx;
      kxy += m * vfx * vfy;
      kyy += m * vfy * vfy;
      fl2 += vfx * vfx + vfy * vfy;
      double e = 0.5 * m * (vfx * vfx + vfy * vfy);
      if constexpr (kFriction) {
        const double w = s.omega[g] + half_dt * alpha;
        e += 0.5 * w * w / in.inv_inertia[g];
      }
      ke += e;
    }
    vx = (vx + dt * ax) * c.velocity_decay;
    vy = (vy + dt * ay) * c.velocity_decay;
    if constexpr (kFriction) {
      const double w = (s.omega[g] + dt * alpha) * c.velocity_decay;
      s.omega[g] = w;
      s.omega_est[g] = w + half_dt * alpha;
    }
    // Non-affine motion (the skin test) and own y motion (the MSD) exclude the servo's remap.
    const double ux = s.skin_ux[g] + dt * (vx - shear_rate * (y0 - mid_height));
    const double uy = s.skin_uy[g] + dt * vy;
    s.skin_ux[g] = ux;
    s.skin_uy[g] = uy;
    max_u2 = std::max(max_u2, ux * ux + uy * uy);
    s.displacement_y[g] += dt * vy;
    double x = (s.x[g] + dt * vx) * c.scale_x;
    double y = (y0 + dt * vy) * c.scale_y;
    crossings += wrap_into_cell(c.box_after, x, y, vx) != 0 ? 1 : 0;
    // After the wrap: a grain that crossed carries its velocity in the frame of its new image.
    s.vx_est[g] = vx + half_dt * ax;
    s.vy_est[g] = vy + half_dt * ay;
    s.x[g] = x;
    s.y[g] = y;
    s.vx[g] = vx;
    s.vy[g] = vy;
  }
  GrainSums sums;
  sums.kinetic_xx = kxx;
  sums.kinetic_xy = kxy;
  sums.kinetic_yy = kyy;
  sums.kinetic_energy = ke;
  sums.fluctuation_sq = fl2;
  sums.max_skin_displacement_sq = max_u2;
  sums.crossings = crossings;
  return sums;
}

}  // namespace shearcell
