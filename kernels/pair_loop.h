#pragma once
// The one generic pair loop, templated on a contact law (contact_evaluators.h: an evaluator type,
// as HOOMD-blue's EvaluatorPair*): the frictional and frictionless kernels, the double and
// mixed-precision kernels and the stress sampling variant are instantiations of this one body.
//
// Phase one of the two-phase force evaluation: every listed pair computes its own force (no write
// conflicts, so any split of [begin, end) over threads is race-free and the result is independent
// of the split), and the per-grain sums are formed in a fixed order (per force segment,
// segment_sums.h, and in integrate.h for the pairs between segments), which makes the trajectory
// bit-identical for any thread count. In the step the forces live only in a thread's small ring
// buffer (pair_pass.h) until they are summed; storing them per pair is optional.
//
// Vectorisation. Pairs are processed in blocks of kPairBlock, each in four stages:
//   0. load both grains of every pair into block buffers: from the grain view (grain_view.h) or,
//      without a view, with gathers from the grain arrays;
//   1. separations and contact tests (the shared code of lees_edwards.h);
//   2. square roots, with SIMD instructions (simd.h, sqrt_block);
//   3. forces: the law's evaluator, per pair.
// Stages 1 and 3 are plain `omp simd` loops. Every block is padded to whole vectors, so every pair
// goes through the same vector code whatever block or thread it falls in: its force does not
// depend on the split.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "kernels/contact_evaluators.h"
#include "kernels/contact_law.h"
#include "kernels/grain_view.h"
#include "kernels/lees_edwards.h"
#include "kernels/simd.h"

namespace shearcell {

struct PairForceInput {
  const double* __restrict x;
  const double* __restrict y;
  const double* __restrict vx;
  const double* __restrict vy;
  const double* __restrict omega;  ///< unused by frictionless laws
  const double* __restrict radius;
  const std::int32_t* __restrict pair_i;
  const std::int32_t* __restrict pair_j;
  const double* __restrict damping;  ///< eta_n per pair
  /// Optional: the grain view (see GrainView); when given, the pair loop reads the grains' x, y,
  /// vx, vy (and omega, radius: frictional laws) from it instead of from the arrays above.
  const double* __restrict view = nullptr;
  /// Per pair, R_i + R_j: frictionless laws take the contact distance from here (they read no
  /// radius), frictional laws from the radii, which their rolling velocity needs anyway.
  const double* __restrict contact_distance = nullptr;
};

struct PairForceOutput {
  /// Per pair: force on j (its opposite acts on i). compute_pair_forces requires them;
  /// compute_segment_forces writes them only when not null (tests and diagnostics read them; the
  /// step does not, and skipping these streams saves 24 bytes of writes per pair).
  double* __restrict fx;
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

/// A law's per-call constants, and its per-pair evaluator, in the arithmetic precision Real.
template <class Law, class Real>
using LawParameters = typename Law::template Parameters<Real>;
template <class Law, class Real>
using LawEvaluator = typename Law::template Evaluator<Real>;

namespace detail {

/// Pairs per block: the stage buffers (about 20 kB) stay in L1 between the stages.
inline constexpr std::size_t kPairBlock = 128;
/// Every block is padded to a multiple of this many entries, at least the widest vector of any
/// stage, so that every entry goes through the vector body of every loop. A remainder loop would
/// contract multiply-adds differently (scalar code against vector code), and an entry's force
/// would then depend on where the block boundaries fall, i.e. on the thread count.
inline constexpr std::size_t kPairLanes = 32;

struct PairAccumulator {
  double vxx = 0, vxy = 0, vyx = 0, vyy = 0;
  std::int64_t contacts = 0;
};

/// One pair through the law's evaluator. A function of its own, called from the force loop: an
/// object inside an `omp simd` loop whose address is taken (as an evaluator's is by its member
/// call) becomes a per-lane array in GCC's lowering, and that loop then no longer vectorises.
/// Here the evaluator is a plain local of an inlined function, which GCC splits into registers.
template <class Law, class Real>
inline ContactForce<Real> evaluate_contact(ContactPair<Real> pair,
                                           const LawParameters<Law, Real>& parameters,
                                           Real& spring) {
  return LawEvaluator<Law, Real>(pair, parameters).evaluate(spring);
}

/// The pair loop over `padded` entries, a multiple of kPairLanes and at most kPairBlock: entry k
/// joins grains li[k] and lj[k] with damping eta[k], contact distance reach_in[k] (frictionless
/// laws; frictional ones add the radii) and tangential spring xi_inout[k] (frictional laws;
/// updated in place), and its force on lj[k] goes to fx_out[k], fy_out[k], ft_out[k]. An entry
/// with li[k] == lj[k] is a placeholder (for a pair evaluated elsewhere, or padding; its contact
/// distance must be positive): it is treated as not touching, yields exact zeros and reads no
/// grain but lj[k].
template <class Law, class Real, bool kSample>
inline void pair_lanes(const LeesEdwardsBox& b, const LawParameters<Law, Real>& c,
                       const PairForceInput& in, std::size_t padded,
                       const std::int32_t* __restrict li, const std::int32_t* __restrict lj,
                       const double* __restrict eta, const double* __restrict reach_in,
                       double* __restrict xi_inout, double* __restrict fx_out,
                       double* __restrict fy_out, double* __restrict ft_out, PairAccumulator& acc) {
  const LawParameters<Law, Real> parameters = c;  // a local copy: no store can alias it

  // Stage 0: both grains of every entry, field by field (x, y, vx, vy, and for frictional laws
  // omega and the radius).
  constexpr int kFields = Law::kFriction ? 6 : 4;
  alignas(64) double gi[kFields][kPairBlock], gj[kFields][kPairBlock];
  {
    double* fi[kFields];
    double* fj[kFields];
    for (int f = 0; f < kFields; ++f) {
      fi[f] = gi[f];
      fj[f] = gj[f];
    }
    if (in.view != nullptr) {
      load_view<Law::kFriction>(in.view, li, padded, fi);
      load_view<Law::kFriction>(in.view, lj, padded, fj);
    } else {
      const double* const arrays[6] = {in.x, in.y, in.vx, in.vy, in.omega, in.radius};
      for (int f = 0; f < kFields; ++f) {
        const double* __restrict a = arrays[f];
        double* __restrict ti = fi[f];
        double* __restrict tj = fj[f];
#pragma omp simd
        for (std::size_t k = 0; k < padded; ++k) {
          ti[k] = a[li[k]];
          tj[k] = a[lj[k]];
        }
      }
    }
  }
  const double* __restrict xi = gi[GrainView::kX];
  const double* __restrict yi = gi[GrainView::kY];
  const double* __restrict vxi = gi[GrainView::kVx];
  const double* __restrict vyi = gi[GrainView::kVy];
  const double* __restrict xj = gj[GrainView::kX];
  const double* __restrict yj = gj[GrainView::kY];
  const double* __restrict vxj = gj[GrainView::kVx];
  const double* __restrict vyj = gj[GrainView::kVy];
  // Frictional laws only (a frictionless block has no such rows: these then point at x, unread).
  const double* __restrict wi = gi[Law::kFriction ? GrainView::kOmega : 0];
  const double* __restrict ri_b = gi[Law::kFriction ? GrainView::kRadius : 0];
  const double* __restrict wj = gj[Law::kFriction ? GrainView::kOmega : 0];
  const double* __restrict rj_b = gj[Law::kFriction ? GrainView::kRadius : 0];

  // Stage buffers: separation (double, as it was formed), image index, |r| or the contact distance
  // (Real) whose root the middle stage takes, and the contact test as a factor 1 or 0.
  alignas(64) double sep_x[kPairBlock], sep_y[kPairBlock];
  alignas(64) std::int32_t image[kPairBlock];
  alignas(64) Real root[kPairBlock], touch[kPairBlock], reach[kPairBlock];

  // Stage 1: separations.
#pragma omp simd
  for (std::size_t k = 0; k < padded; ++k) {
    const PairSeparation s = separation(b, xi[k], yi[k], xj[k], yj[k]);
    sep_x[k] = s.dx;
    sep_y[k] = s.dy;
    image[k] = s.image;
    const Real dx = Real(s.dx), dy = Real(s.dy);
    const Real contact_distance = Real(Law::kFriction ? ri_b[k] + rj_b[k] : reach_in[k]);
    const Real r2 = dx * dx + dy * dy;
    // Far pairs evaluate at a safe distance and are masked out, so the loops have no branch. The
    // mask enters the force stage as a factor: a multiplication gives GCC no repeated condition
    // to thread into branches, which would keep it from vectorising that loop.
    const bool touching = (r2 < contact_distance * contact_distance) & (li[k] != lj[k]);
    root[k] = touching ? r2 : contact_distance * contact_distance;
    touch[k] = touching ? Real(1) : Real(0);
    reach[k] = contact_distance;
  }

  // Stage 2: the roots.
  sqrt_block(root, padded);

  // Stage 3: forces.
  double vxx = acc.vxx, vxy = acc.vxy, vyx = acc.vyx, vyy = acc.vyy;
  std::int64_t contacts = acc.contacts;
#pragma omp simd reduction(+ : vxx, vxy, vyx, vyy, contacts)
  for (std::size_t k = 0; k < padded; ++k) {
    double dvx_d, dvy_d;
    relative_velocity(b, image[k], vxi[k], vyi[k], vxj[k], vyj[k], dvx_d, dvy_d);
    const Real dx = Real(sep_x[k]), dy = Real(sep_y[k]), dvx = Real(dvx_d), dvy = Real(dvy_d);
    const Real contact_distance = reach[k];
    const Real on = touch[k];
    const Real r = root[k];
    const Real inv_r = Real(1) / r;
    const Real nx = dx * inv_r, ny = dy * inv_r;
    // Far pairs took the root of contact_distance^2, which is exactly contact_distance (a
    // correctly rounded sqrt(x * x) is |x| in binary floating point): their overlap is 0.
    const Real overlap = contact_distance - r;
    Real spring = Law::kFriction ? Real(xi_inout[k]) : Real(0);
    const ContactForce<Real> f = evaluate_contact<Law, Real>(
        ContactPair<Real>{nx, ny, overlap, dvx, dvy, Real(eta[k]), on, Real(wi[k]), Real(ri_b[k]),
                          Real(wj[k]), Real(rj_b[k])},
        parameters, spring);
    Real fx = f.normal * nx, fy = f.normal * ny;
    if constexpr (Law::kFriction) {
      xi_inout[k] = double(spring);
      ft_out[k] = double(f.tangential);
      fx -= f.tangential * ny;
      fy += f.tangential * nx;
    }
    fx_out[k] = double(fx);
    fy_out[k] = double(fy);
    if constexpr (kSample) {
      // f on i from j is -F; l = r_i - r_j = -(dx, dy): f_a l_b = F_a d_b.
      vxx += double(fx) * sep_x[k];
      vxy += double(fx) * sep_y[k];
      vyx += double(fy) * sep_x[k];
      vyy += double(fy) * sep_y[k];
      contacts += static_cast<std::int64_t>(on);
    }
  }
  acc.vxx = vxx;
  acc.vxy = vxy;
  acc.vyx = vyx;
  acc.vyy = vyy;
  acc.contacts = contacts;
}

/// The pair loop over `count` <= kPairBlock entries, in place as pair_lanes; a block whose length
/// is not a multiple of kPairLanes goes through local buffers padded with placeholders.
template <class Law, class Real, bool kSample>
inline void pair_block(const LeesEdwardsBox& b, const LawParameters<Law, Real>& c,
                       const PairForceInput& in, std::size_t count, const std::int32_t* bi,
                       const std::int32_t* bj, const double* eta, const double* reach, double* xi,
                       double* fx_out, double* fy_out, double* ft_out, PairAccumulator& acc) {
  if (count % kPairLanes == 0) {
    pair_lanes<Law, Real, kSample>(b, c, in, count, bi, bj, eta, reach, xi, fx_out, fy_out, ft_out,
                                   acc);
    return;
  }
  const std::size_t padded = (count + kPairLanes - 1) / kPairLanes * kPairLanes;
  alignas(64) std::int32_t li[kPairBlock], lj[kPairBlock];
  alignas(64) double leta[kPairBlock], lreach[kPairBlock], lxi[kPairBlock];
  alignas(64) double lfx[kPairBlock], lfy[kPairBlock], lft[kPairBlock];
  for (std::size_t k = 0; k < count; ++k) {
    li[k] = bi[k];
    lj[k] = bj[k];
    leta[k] = eta[k];
    lreach[k] = Law::kFriction ? 1.0 : reach[k];
    lxi[k] = Law::kFriction ? xi[k] : 0.0;
  }
  for (std::size_t k = count; k < padded; ++k) {
    li[k] = lj[k] = bj[0];
    leta[k] = lxi[k] = 0.0;
    lreach[k] = 1.0;  // any positive distance: a placeholder only needs a finite direction
  }
  pair_lanes<Law, Real, kSample>(b, c, in, padded, li, lj, leta, lreach, lxi, lfx, lfy, lft, acc);
  for (std::size_t k = 0; k < count; ++k) {
    fx_out[k] = lfx[k];
    fy_out[k] = lfy[k];
    if constexpr (Law::kFriction) {
      ft_out[k] = lft[k];
      xi[k] = lxi[k];
    }
  }
}

template <bool kSample>
PairSums to_sums(const PairAccumulator& acc) {
  PairSums sums;
  if constexpr (kSample) {
    sums.virial_xx = acc.vxx;
    sums.virial_xy = acc.vxy;
    sums.virial_yx = acc.vyx;
    sums.virial_yy = acc.vyy;
    sums.contacts = acc.contacts;
  }
  return sums;
}

/// Pairs [first, first + count) of the list (count <= kPairBlock) through pair_block.
template <class Law, class Real, bool kSample>
inline void pair_block_at(const LeesEdwardsBox& b, const LawParameters<Law, Real>& c,
                          const PairForceInput& in, const PairForceOutput& out, std::size_t first,
                          std::size_t count, PairAccumulator& acc) {
  // Frictionless laws have no tangential arrays, frictional ones no contact distances (null
  // pointers, not to be offset).
  pair_block<Law, Real, kSample>(b, c, in, count, in.pair_i + first, in.pair_j + first,
                                 in.damping + first,
                                 Law::kFriction ? nullptr : in.contact_distance + first,
                                 Law::kFriction ? out.spring + first : nullptr, out.fx + first,
                                 out.fy + first, Law::kFriction ? out.ft + first : nullptr, acc);
}

}  // namespace detail

/// Forces of pairs [begin, end) in list order. Real is the arithmetic precision after the
/// separation (which is always formed in double from double positions); kSample adds the stress
/// sums.
template <class Law, class Real, bool kSample>
PairSums compute_pair_forces(const LeesEdwardsBox& box, const ContactParameters& law, double dt,
                             const PairForceInput& in, const PairForceOutput& out,
                             std::size_t begin, std::size_t end) {
  const LeesEdwardsBox b = box;  // a local copy: no store in the loops can alias it
  const LawParameters<Law, Real> c(law, dt);
  detail::PairAccumulator acc;
  for (std::size_t first = begin; first < end; first += detail::kPairBlock) {
    const std::size_t count = std::min(end - first, detail::kPairBlock);
    detail::pair_block_at<Law, Real, kSample>(b, c, in, out, first, count, acc);
  }
  return detail::to_sums<kSample>(acc);
}

}  // namespace shearcell
