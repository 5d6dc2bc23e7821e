#pragma once
// Phase two of the force evaluation fused with the integrator: one pass over grains completes each
// grain's pair force sum in a fixed order (the pair pass left the sum over the pairs within the
// grain's force segment; the few others are added here), completes the previous step's velocity
// (v(n), used for sampled kinetic stress), kicks to v(n + 1/2), drifts, applies the affine cell
// deformation of the servo, brings grains back into the Lees–Edwards cell and accumulates the
// displacements the skin test and the MSD need. One read and one write of every grain array per
// step, plus the grain view the next pair pass reads (grain_view.h). The velocity estimate v~ is
// written to the view only: the grain arrays' copy of it is refreshed from the view when a reader
// needs it (Simulation::sync_velocity_estimates), which saves three of the pass's eleven array
// writes.
//
// Scheme (velocity Verlet in leapfrog form, ARCHITECTURE.md): the state between steps is x(n),
// v(n - 1/2), the pair forces F(n) = F(x(n), v~(n)) and v~(n), the velocity estimate the
// velocity-dependent forces see (last line below).
//   v(n)       = v(n - 1/2) + dt/2 a(n)            (sampled steps only; not stored)
//   v(n + 1/2) = v(n - 1/2) + dt a(n)
//   x(n + 1)   = (x(n) + dt v(n + 1/2)) scaled by the cell deformation, wrapped into the cell
//   v~(n + 1)  = v(n + 1/2) + dt/2 a(n)             (the velocity the next pair pass sees)
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kernels/grain_view.h"
#include "kernels/lees_edwards.h"
#include "kernels/segment_sums.h"

namespace shearcell {

struct GrainPassInput {
  // Pair forces: each grain's sum over the pairs within its force segment (segment_sums.h,
  // SegmentSums), and the list of the other ("far") pairs' j terms, sorted by grain then pair:
  // entry k adds far record far_slot[k] (kFarRecord doubles: F_x, F_y[, F_t]) to far_grain[k].
  // A frictional pass adds the far terms to the near sums in place, so that afterwards they hold
  // each grain's whole force (the next pair pass writes them anew); a frictionless one leaves
  // them as they were.
  double* __restrict near_fx;
  double* __restrict near_fy;
  double* __restrict near_ft;  ///< frictional only
  const double* __restrict far_force;
  const std::int32_t* __restrict far_grain;
  const std::int32_t* __restrict far_slot;
  std::size_t far_count;
  const double* __restrict radius;
  const double* __restrict mass;
  const double* __restrict inv_mass;
  const double* __restrict inv_inertia;  ///< frictional only
};

struct GrainPassState {
  double* __restrict x;
  double* __restrict y;
  double* __restrict vx;
  double* __restrict vy;
  double* __restrict omega;    ///< frictional only
  double* __restrict skin_ux;  ///< non-affine displacement since the list was built
  double* __restrict skin_uy;
  /// Each grain's own accumulated y motion (for the MSD and saved frames); null: not tracked, for
  /// a run that needs neither (the pass then skips that array).
  double* __restrict displacement_y;
  /// The grain view the next pair pass reads (grain_view.h), written as grains move: positions,
  /// the v(n + 1) estimate (held nowhere else) and radii.
  double* __restrict view;
};

struct GrainPassControl {
  LeesEdwardsBox box_before;  ///< the cell during this step (offset and H at time n)
  LeesEdwardsBox box_after;   ///< the cell at n + 1: offset advanced, H deformed by the servo
  double dt = 0;
  double scale_x = 1.0;         ///< affine deformation of positions (isotropic compression only)
  double scale_y = 1.0;         ///< H(n+1) / H(n)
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

  /// Combines the sums of two sets of grains (in a caller-fixed order: the kinetic sums round).
  GrainSums& operator+=(const GrainSums& o) {
    kinetic_xx += o.kinetic_xx;
    kinetic_xy += o.kinetic_xy;
    kinetic_yy += o.kinetic_yy;
    kinetic_energy += o.kinetic_energy;
    fluctuation_sq += o.fluctuation_sq;
    max_skin_displacement_sq = std::max(max_skin_displacement_sq, o.max_skin_displacement_sq);
    crossings += o.crossings;
    return *this;
  }
};

namespace detail {
/// Grains per block of the grain pass: the gathered forces stay in L1 for the integration stage.
inline constexpr std::size_t kGrainBlock = 256;
}  // namespace detail

namespace detail {
// One pass over a block of grains, kept whole so that every stream is read once and the loops
// stay fused for the vectoriser (FullStep and Integrate in bench_kernels guard it).
template <bool kFriction, bool kSample, bool kTrackY>
GrainSums integrate_grain_blocks(  // NOLINT(readability-function-size)
    const GrainPassControl& c, const GrainPassInput& in, const GrainPassState& s, std::size_t begin,
    std::size_t end) {
  double kxx = 0, kxy = 0, kyy = 0, ke = 0, fl2 = 0, max_u2 = 0;
  std::int64_t crossings = 0;
  const double dt = c.dt, half_dt = 0.5 * c.dt;
  const double shear_rate = c.box_before.shear_rate;
  const double mid_height = 0.5 * c.box_before.height;
  const double scale_x = c.scale_x, scale_y = c.scale_y, decay = c.velocity_decay;
  const LeesEdwardsBox after = c.box_after;  // a local copy: no store below can alias it
  // Local copies of the array pointers, for the same reason.
  double* __restrict near_fx = in.near_fx;
  double* __restrict near_fy = in.near_fy;
  double* __restrict near_ft = in.near_ft;
  const double* __restrict far_force = in.far_force;
  const std::int32_t* __restrict far_grain = in.far_grain;
  const std::int32_t* __restrict far_slot = in.far_slot;
  constexpr std::size_t kRecord = kFarRecord<kFriction>;
  const double* __restrict radius = in.radius;
  const double* __restrict mass = in.mass;
  const double* __restrict inv_mass = in.inv_mass;
  const double* __restrict inv_inertia = in.inv_inertia;
  double* __restrict px = s.x;
  double* __restrict py = s.y;
  double* __restrict pvx = s.vx;
  double* __restrict pvy = s.vy;
  double* __restrict pomega = s.omega;
  double* __restrict pskin_ux = s.skin_ux;
  double* __restrict pskin_uy = s.skin_uy;
  double* __restrict pdisplacement_y = s.displacement_y;

  // Below this x, x / L rounds below 1 (with a wide margin), so wrap_into_cell leaves x alone.
  const double x_inside = after.length * (1.0 - 0x1p-40);
  // Where a block's force sums are completed and read. Frictional: in the near sums themselves,
  // which saves copying three arrays per block; the far terms added here are gone when the next
  // pair pass writes the sums anew, so between steps (checkpoints, gather_forces) the arrays hold
  // the pair pass's sums. Frictionless: in a copy here, because its two arrays, once written,
  // go back to memory at large N, which costs more than the copy. `FullStep/Frictional/Double`
  // and `FullStep/Frictionless/Double` at N = 58,000 (bench_kernels) guard the choice.
  constexpr bool kInPlace = kFriction;
  alignas(64) double block_fx[kInPlace ? 1 : kGrainBlock], block_fy[kInPlace ? 1 : kGrainBlock];
  // The block's v(n + 1) estimates, on their way to the view.
  alignas(64) double block_vx_est[kGrainBlock], block_vy_est[kGrainBlock];
  alignas(64) double block_omega_est[kGrainBlock];
  // 64-bit like every other value of the integration loop, so its vector length is 8 doubles and a
  // grain's arithmetic does not depend on where a block ends (remainder loops contract
  // multiply-adds differently).
  alignas(64) std::int64_t outside[kGrainBlock];
  // The first far term of a grain at or after `begin`.
  std::size_t far = static_cast<std::size_t>(
      std::lower_bound(far_grain, far_grain + in.far_count, static_cast<std::int32_t>(begin)) -
      far_grain);
  for (std::size_t first = begin; first < end; first += kGrainBlock) {
    const std::size_t count = end - first < kGrainBlock ? end - first : kGrainBlock;
    // Stage 1: each grain's near sum, then its far terms in ascending pair order. The order is
    // Simulation::gather_forces's too, so the v(n) it reconstructs equals the integrator's.
    double* __restrict sum_x = kInPlace ? near_fx + first : block_fx;
    double* __restrict sum_y = kInPlace ? near_fy + first : block_fy;
    double* __restrict sum_t = kFriction ? near_ft + first : nullptr;
    if constexpr (!kInPlace) {
      std::copy(near_fx + first, near_fx + first + count, block_fx);
      std::copy(near_fy + first, near_fy + first + count, block_fy);
    }
    const auto block_end = static_cast<std::int32_t>(first + count);
    for (; far < in.far_count && far_grain[far] < block_end; ++far) {
      const std::size_t k = static_cast<std::size_t>(far_grain[far]) - first;
      const double* record = far_force + kRecord * static_cast<std::size_t>(far_slot[far]);
      sum_x[k] += record[0];
      sum_y[k] += record[1];
      if constexpr (kFriction) sum_t[k] += record[2];
    }

    // Stage 2.
    std::int64_t leaving = 0;
#pragma omp simd reduction(+ : kxx, kxy, kyy, ke, fl2, leaving) reduction(max : max_u2)
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t g = first + k;
      const double ax = sum_x[k] * inv_mass[g], ay = sum_y[k] * inv_mass[g];
      double vx = pvx[g], vy = pvy[g];
      const double y0 = py[g];
      double alpha = 0;
      if constexpr (kFriction) alpha = -radius[g] * sum_t[k] * inv_inertia[g];
      if constexpr (kSample) {
        const double vfx = vx + half_dt * ax - shear_rate * (y0 - mid_height);
        const double vfy = vy + half_dt * ay;
        const double m = mass[g];
        kxx += m * vfx * vfx;
        kxy += m * vfx * vfy;
        kyy += m * vfy * vfy;
        fl2 += vfx * vfx + vfy * vfy;
        double e = 0.5 * m * (vfx * vfx + vfy * vfy);
        if constexpr (kFriction) {
          const double w = pomega[g] + half_dt * alpha;
          e += 0.5 * w * w / inv_inertia[g];
        }
        ke += e;
      }
      vx = (vx + dt * ax) * decay;
      vy = (vy + dt * ay) * decay;
      if constexpr (kFriction) {
        const double w = (pomega[g] + dt * alpha) * decay;
        pomega[g] = w;
        block_omega_est[k] = w + half_dt * alpha;
      }
      // Non-affine motion (the skin test) and own y motion (the MSD) exclude the servo's remap.
      const double ux = pskin_ux[g] + dt * (vx - shear_rate * (y0 - mid_height));
      const double uy = pskin_uy[g] + dt * vy;
      pskin_ux[g] = ux;
      pskin_uy[g] = uy;
      // Not std::max: its reference arguments turn the reduction into a per-lane array in GCC's
      // `omp simd` lowering, which then fails to vectorise.
      const double u2 = ux * ux + uy * uy;
      max_u2 = u2 > max_u2 ? u2 : max_u2;
      if constexpr (kTrackY) pdisplacement_y[g] += dt * vy;
      const double x = (px[g] + dt * vx) * scale_x;
      const double y = (y0 + dt * vy) * scale_y;
      // wrap_into_cell is the identity for a grain inside the cell, so only the few that left it
      // take it, in stage 3 (its floor() has no SIMD form under GCC's default trapping math). Near
      // x = L the identity fails (x / L rounds to 1), so that sliver counts as outside too.
      // `&`, not `&&`: short-circuit branches that GCC's if-conversion cannot flatten.
      const bool inside = (x >= 0.0) & (x < x_inside) & (y >= 0.0) & (y < after.height);
      outside[k] = inside ? 0 : 1;
      leaving += inside ? 0 : 1;
      block_vx_est[k] = vx + half_dt * ax;
      block_vy_est[k] = vy + half_dt * ay;
      px[g] = x;
      py[g] = y;
      pvx[g] = vx;
      pvy[g] = vy;
    }

    // Stage 3: grains that left the cell come back through the image they entered.
    if (leaving != 0) {
      for (std::size_t k = 0; k < count; ++k) {
        if (outside[k] == 0) continue;
        const std::size_t g = first + k;
        double x = px[g], y = py[g], vx = pvx[g];
        crossings += wrap_into_cell(after, x, y, vx) != 0 ? 1 : 0;
        // After the wrap: a grain that crossed carries its velocity in the frame of its new image.
        block_vx_est[k] = vx + half_dt * (sum_x[k] * inv_mass[g]);
        px[g] = x;
        py[g] = y;
        pvx[g] = vx;
      }
    }
    double* view = s.view + GrainView::stride(kFriction) * first;
    if constexpr (kFriction)
      store_grain_view(view, 0, count, px + first, py + first, block_vx_est, block_vy_est,
                       block_omega_est, radius + first);
    else
      store_grain_view(view, 0, count, px + first, py + first, block_vx_est, block_vy_est);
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
}  // namespace detail

/// The grain pass over grains [begin, end), in blocks of kGrainBlock, each in three stages: the
/// force sums (the near sums, plus the far terms in a scalar loop), the integration proper as one
/// `omp simd` loop over the block, and the Lees–Edwards wrap of the few grains that left the cell;
/// then the block's grain view. Each grain's result is independent of the block it falls in: every
/// value of the vector loop is 64-bit, so its vector length is 8, and blocks start on multiples of
/// 8 when `begin` does (the engine's chunks start on multiples of 16), which leaves only the last
/// grains of the array to the remainder loop.
template <bool kFriction, bool kSample>
GrainSums integrate_grains(const GrainPassControl& c, const GrainPassInput& in,
                           const GrainPassState& s, std::size_t begin, std::size_t end) {
  return s.displacement_y != nullptr
             ? detail::integrate_grain_blocks<kFriction, kSample, true>(c, in, s, begin, end)
             : detail::integrate_grain_blocks<kFriction, kSample, false>(c, in, s, begin, end);
}

}  // namespace shearcell
