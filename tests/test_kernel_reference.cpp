// The optimised pair kernels (blocked, vectorised, reading the grain view) against a plain scalar
// per-pair loop written here from the contact law of docs/physics.md, on a random dense sheared
// packing with pairs straddling the Lees–Edwards boundary: frictional and frictionless agree to
// round-off in double and within float tolerance in mixed precision, including the stress sums.
// Also: a pair's force does not depend on where the list is split (the thread-count invariance
// of the step rests on it), the per-grain sums and far records the pair pass forms (also from
// stored pair forces) are the plain force sums and do not depend on how threads share the work,
// storing the pair forces does not change the step, and the grain pass matches a scalar leapfrog.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "engine_fixtures.h"
#include "kernels/grain_view.h"
#include "kernels/integrate.h"
#include "kernels/pair_loop.h"
#include "kernels/pair_pass.h"
#include "kernels/segment_sums.h"
#include "src/engine/kernel_arguments.h"
#include "src/engine/parallel_passes.h"

namespace shearcell {
namespace {

/// One pair's result.
struct PairResult {
  double fx = 0, fy = 0, ft = 0, spring = 0;
};

struct ReferenceSums {
  double vxx = 0, vxy = 0, vyx = 0, vyy = 0;
  std::int64_t contacts = 0;
};

/// The reference: the textbook formulas, one pair at a time, without the kernel's helpers.
std::vector<PairResult> reference_forces(const Simulation& sim, bool friction,
                                         ReferenceSums& sums) {
  const Grains& g = sim.grains;
  const NeighborList& l = sim.list;
  const LeesEdwardsBox& box = sim.box;
  const ContactParameters& law = sim.parameters().law;
  const double dt = sim.parameters().dt;
  std::vector<PairResult> out(l.pairs());
  sums = {};
  for (std::size_t p = 0; p < l.pairs(); ++p) {
    const std::size_t i = l.pair_i[p], j = l.pair_j[p];
    // Minimum image: the copy of j whose y is nearest, shifted by the offset per cell crossed,
    // and moving gamma_dot H faster per cell up.
    double dy = g.y[j] - g.y[i];
    const double images = std::round(dy / box.height);
    dy -= images * box.height;
    double dx = g.x[j] - g.x[i] - images * box.offset;
    dx -= box.length * std::round(dx / box.length);
    const double dvx = g.vx_est[j] - g.vx_est[i] - images * box.shear_rate * box.height;
    const double dvy = g.vy_est[j] - g.vy_est[i];
    const double r = std::sqrt(dx * dx + dy * dy);
    const double overlap = g.radius[i] + g.radius[j] - r;
    PairResult& res = out[p];
    if (overlap <= 0) continue;  // not touching: no force, the spring is forgotten
    const double nx = dx / r, ny = dy / r;
    const double vn = dvx * nx + dvy * ny;
    const double fn = std::max(0.0, law.normal_stiffness * overlap - l.damping[p] * vn);
    res.fx = fn * nx;
    res.fy = fn * ny;
    if (friction) {
      // t = (-n_y, n_x); v_t of j's contact point relative to i's.
      const double vt =
          -dvx * ny + dvy * nx - (g.omega_est[i] * g.radius[i] + g.omega_est[j] * g.radius[j]);
      double xi = l.spring[p] + vt * dt;
      double ft = -law.tangential_stiffness * xi;
      const double cap = law.friction * fn;
      if (std::fabs(ft) > cap) {
        ft = ft > 0 ? cap : -cap;
        xi = -ft / law.tangential_stiffness;
      }
      res.ft = ft;
      res.spring = xi;
      res.fx -= ft * ny;
      res.fy += ft * nx;
    }
    sums.vxx += res.fx * dx;
    sums.vxy += res.fx * dy;
    sums.vyx += res.fy * dx;
    sums.vyy += res.fy * dy;
    ++sums.contacts;
  }
  return out;
}

/// The engine's kernel over the whole list, split at `splits` (each piece a separate call, as
/// the threads' chunks are), with or without the grain view.
template <class Law, class Real>
std::vector<PairResult> kernel_forces(Simulation& sim, bool use_view,
                                      const std::vector<std::size_t>& splits, PairSums& sums) {
  Grains& g = sim.grains;
  NeighborList& l = sim.list;
  // The view as the engine's grain pass leaves it.
  std::vector<double, AlignedAllocator<double>> view(GrainView::stride(Law::kFriction) * g.size());
  if constexpr (Law::kFriction)
    store_grain_view(view.data(), 0, g.size(), g.x.data(), g.y.data(), g.vx_est.data(),
                     g.vy_est.data(), g.omega_est.data(), g.radius.data());
  else
    store_grain_view(view.data(), 0, g.size(), g.x.data(), g.y.data(), g.vx_est.data(),
                     g.vy_est.data());
  PairForceInput in = pair_force_input(g, l);
  in.view = use_view ? view.data() : nullptr;
  std::vector<double> fx(l.pairs()), fy(l.pairs()), ft(l.pairs()),
      spring(l.spring.begin(), l.spring.end());
  const PairForceOutput out{fx.data(), fy.data(), Law::kFriction ? ft.data() : nullptr,
                            Law::kFriction ? spring.data() : nullptr};
  sums = {};
  std::size_t begin = 0;
  std::vector<std::size_t> ends = splits;
  ends.push_back(l.pairs());
  for (std::size_t end : ends) {
    sums += compute_pair_forces<Law, Real, true>(sim.box, sim.parameters().law, sim.parameters().dt,
                                                 in, out, begin, end);
    begin = end;
  }
  std::vector<PairResult> res(l.pairs());
  for (std::size_t p = 0; p < l.pairs(); ++p)
    res[p] = {fx[p], fy[p], Law::kFriction ? ft[p] : 0.0, Law::kFriction ? spring[p] : 0.0};
  return res;
}

/// A dense frictional or frictionless packing sheared fast enough that the offset is well away
/// from zero, with random velocities and spins on top of the shear flow so that every term of the
/// contact law is exercised.
Simulation sheared_packing(bool friction) {
  Simulation sim;
  testing::dense_packing(sim, 400, 1.0, 0.84, friction, 7, 0.3);
  for (int k = 0; k < 300; ++k) sim.advance();
  sim.sync_velocity_estimates();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Grains& g = sim.grains;
  for (std::size_t k = 0; k < g.size(); ++k) {
    g.vx_est[k] += u(rng);
    g.vy_est[k] += u(rng);
    if (friction) g.omega_est[k] += u(rng);
  }
  return sim;
}

std::int64_t image_pairs(const Simulation& sim) {
  std::int64_t count = 0;
  for (std::size_t p = 0; p < sim.list.pairs(); ++p) {
    const std::size_t i = sim.list.pair_i[p], j = sim.list.pair_j[p];
    count += std::fabs(sim.grains.y[j] - sim.grains.y[i]) > 0.5 * sim.box.height ? 1 : 0;
  }
  return count;
}

/// Largest |kernel - reference| over all pairs and components, and the force scale.
double worst_difference(const std::vector<PairResult>& a, const std::vector<PairResult>& b,
                        double& scale) {
  double worst = 0;
  scale = 0;
  for (std::size_t p = 0; p < a.size(); ++p) {
    scale = std::max({scale, std::fabs(b[p].fx), std::fabs(b[p].fy)});
    worst = std::max({worst, std::fabs(a[p].fx - b[p].fx), std::fabs(a[p].fy - b[p].fy),
                      std::fabs(a[p].ft - b[p].ft), std::fabs(a[p].spring - b[p].spring) * 500.0});
  }
  return worst;
}

template <class Law, class Real>
void check_against_reference(double tolerance) {
  Simulation sim = sheared_packing(Law::kFriction);
  ASSERT_GT(sim.box.offset, 0.05 * sim.box.length) << "the offset should be well away from zero";
  ASSERT_GT(image_pairs(sim), 10) << "the scene must have pairs straddling the boundary";
  ReferenceSums ref_sums;
  const std::vector<PairResult> ref = reference_forces(sim, Law::kFriction, ref_sums);
  ASSERT_GT(ref_sums.contacts, 300);
  for (bool use_view : {true, false}) {
    PairSums sums;
    const std::vector<PairResult> got = kernel_forces<Law, Real>(sim, use_view, {}, sums);
    double scale = 0;
    const double worst = worst_difference(got, ref, scale);
    EXPECT_LT(worst, tolerance * scale) << (use_view ? "grain view" : "grain arrays");
    EXPECT_EQ(sums.contacts, ref_sums.contacts);
    const double virial_scale = std::fabs(ref_sums.vxx) + std::fabs(ref_sums.vyy);
    EXPECT_NEAR(sums.virial_xx, ref_sums.vxx, tolerance * virial_scale);
    EXPECT_NEAR(sums.virial_xy, ref_sums.vxy, tolerance * virial_scale);
    EXPECT_NEAR(sums.virial_yx, ref_sums.vyx, tolerance * virial_scale);
    EXPECT_NEAR(sums.virial_yy, ref_sums.vyy, tolerance * virial_scale);
  }
}

TEST(KernelReference, FrictionalDoubleMatchesScalarLoop) {
  ASSERT_NO_FATAL_FAILURE((check_against_reference<FrictionalLaw, double>(1e-12)));
}
TEST(KernelReference, FrictionlessDoubleMatchesScalarLoop) {
  ASSERT_NO_FATAL_FAILURE((check_against_reference<FrictionlessLaw, double>(1e-12)));
}
TEST(KernelReference, FrictionalMixedWithinFloatTolerance) {
  ASSERT_NO_FATAL_FAILURE((check_against_reference<FrictionalLaw, float>(2e-5)));
}
TEST(KernelReference, FrictionlessMixedWithinFloatTolerance) {
  ASSERT_NO_FATAL_FAILURE((check_against_reference<FrictionlessLaw, float>(2e-5)));
}

TEST(KernelReference, PairForceDoesNotDependOnTheSplit) {
  // The engine splits the list over threads; blocks and padding must not change a single bit.
  for (bool friction : {true, false}) {
    Simulation sim = sheared_packing(friction);
    PairSums sums;
    auto run = [&](const std::vector<std::size_t>& splits, bool mixed) {
      if (friction)
        return mixed ? kernel_forces<FrictionalLaw, float>(sim, true, splits, sums)
                     : kernel_forces<FrictionalLaw, double>(sim, true, splits, sums);
      return mixed ? kernel_forces<FrictionlessLaw, float>(sim, true, splits, sums)
                   : kernel_forces<FrictionlessLaw, double>(sim, true, splits, sums);
    };
    for (bool mixed : {false, true}) {
      const std::vector<PairResult> whole = run({}, mixed);
      for (const std::vector<std::size_t>& splits :
           {std::vector<std::size_t>{1}, {7, 100}, {13, 31, 257, 600}, {129, 130, 131}}) {
        const std::vector<PairResult> split = run(splits, mixed);
        for (std::size_t p = 0; p < whole.size(); ++p) {
          ASSERT_EQ(whole[p].fx, split[p].fx) << "pair " << p << (mixed ? " (mixed)" : "");
          ASSERT_EQ(whole[p].fy, split[p].fy) << "pair " << p;
          ASSERT_EQ(whole[p].ft, split[p].ft) << "pair " << p;
          ASSERT_EQ(whole[p].spring, split[p].spring) << "pair " << p;
        }
      }
    }
  }
}

TEST(KernelReference, EngineStepMatchesScalarLoop) {
  // The engine's own pair pass: threads, blocks, and the grain view its grain pass just wrote.
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const Simulation before = sheared_packing(true);
    Simulation sim = before;
    sim.advance();
    ASSERT_EQ(sim.list.builds, before.list.builds) << "the step should not rebuild";
    // The pair pass's inputs: the moved grains, and the springs as they were before it.
    Simulation inputs = sim;
    inputs.sync_velocity_estimates();  // the velocities the pair pass saw, from the grain view
    inputs.list.spring = before.list.spring;
    ReferenceSums ref_sums;
    const std::vector<PairResult> ref = reference_forces(inputs, true, ref_sums);
    ASSERT_GT(ref_sums.contacts, 300);
    std::vector<PairResult> got(ref.size());
    for (std::size_t p = 0; p < ref.size(); ++p)
      got[p] = {sim.list.fx[p], sim.list.fy[p], sim.list.ft[p], sim.list.spring[p]};
    double scale = 0;
    const double worst = worst_difference(got, ref, scale);
    EXPECT_LT(worst, 1e-12 * scale) << threads << " threads";
  }
  omp_set_num_threads(1);
}

TEST(KernelReference, VelocityEstimatesComeBackFromTheGrainView) {
  // A step writes v~ to the grain view only (a record of 8 doubles frictional, 4 frictionless);
  // the arrays get it back on request, and recomputing forces from arrays that were not brought
  // back is refused.
  for (const bool friction : {true, false}) {
    Simulation sim = sheared_packing(friction);
    const Grains before = sim.grains;
    sim.advance();
    EXPECT_THROW(sim.recompute_forces(), std::logic_error);
    sim.sync_velocity_estimates();
    const Grains& g = sim.grains;
    ASSERT_EQ(sim.list.grain_view.size(), GrainView::stride(friction) * g.size());
    std::size_t moved = 0;
    for (std::size_t k = 0; k < g.size(); ++k) {
      const double* record = sim.list.grain_view.data() + GrainView::stride(friction) * k;
      ASSERT_EQ(g.x[k], record[GrainView::kX]) << "grain " << k << ", friction " << friction;
      ASSERT_EQ(g.y[k], record[GrainView::kY]) << "grain " << k << ", friction " << friction;
      ASSERT_EQ(g.vx_est[k], record[GrainView::kVx]) << "grain " << k << ", friction " << friction;
      ASSERT_EQ(g.vy_est[k], record[GrainView::kVy]) << "grain " << k << ", friction " << friction;
      if (friction) {
        ASSERT_EQ(g.omega_est[k], record[GrainView::kOmega]) << "grain " << k;
        ASSERT_EQ(g.radius[k], record[GrainView::kRadius]) << "grain " << k;
      }
      moved += g.vx_est[k] != before.vx_est[k] ? 1 : 0;
    }
    EXPECT_GT(moved, g.size() / 2) << "the step should have changed the estimates";
    EXPECT_NO_THROW(sim.recompute_forces());
  }
}

/// Per grain, the pair pass's near sum plus the far terms the grain pass adds, in its order.
struct GrainForce {
  std::vector<double> fx, fy, ft;
};
GrainForce engine_grain_forces(const NeighborList& l, std::size_t n, bool friction) {
  GrainForce g{std::vector<double>(l.near_fx.begin(), l.near_fx.end()),
               std::vector<double>(l.near_fy.begin(), l.near_fy.end()),
               friction ? std::vector<double>(l.near_ft.begin(), l.near_ft.end())
                        : std::vector<double>(n, 0.0)};
  const std::size_t record = l.far_record_size();
  for (std::size_t k = 0; k < l.far_grain.size(); ++k) {
    const std::int32_t a = l.far_grain[k];
    const double* f = l.far_force.data() + record * static_cast<std::size_t>(l.far_slot[k]);
    g.fx[a] += f[0];
    g.fy[a] += f[1];
    if (friction) g.ft[a] += f[2];
  }
  return g;
}

/// Per pair: its far record (SegmentSums: all far pairs in pair order, segment s's from
/// far_start[s]), or -1 for a pair within one segment; recomputed here from the list alone, and
/// checked against the list's own index (far_start, far_pair, pair_slot).
std::vector<std::int64_t> far_records_by_pair(const NeighborList& l) {
  std::vector<std::int64_t> record(l.pairs(), -1);
  std::vector<std::int64_t> segment_count(l.far_start.size(), 0);
  std::int64_t next = 0;
  for (std::size_t p = 0; p < l.pairs(); ++p) {
    const std::size_t si = l.pair_i[p] / kForceSegment, sj = l.pair_j[p] / kForceSegment;
    if (si == sj) continue;
    record[p] = next++;
    ++segment_count[si + 1];
  }
  for (std::size_t s = 0; s + 1 < l.far_start.size(); ++s) {
    segment_count[s + 1] += segment_count[s];
    EXPECT_EQ(segment_count[s + 1], l.far_start[s + 1]) << "segment " << s;
  }
  // And where the segment sums put each pair's j term: j's place in the segment, or after the
  // segment's grains, the pair's rank among the segment's far pairs.
  EXPECT_EQ(l.pair_slot.size(), l.pairs());
  for (std::size_t p = 0; p < l.pairs(); ++p) {
    const std::size_t si = l.pair_i[p] / kForceSegment;
    if (record[p] >= 0) {
      EXPECT_EQ(l.far_pair[static_cast<std::size_t>(record[p])], static_cast<std::int32_t>(p));
      EXPECT_EQ(l.pair_slot[p],
                static_cast<std::int64_t>(kForceSegment) + record[p] - l.far_start[si])
          << "pair " << p;
    } else {
      EXPECT_EQ(static_cast<std::size_t>(l.pair_slot[p]), l.pair_j[p] - si * kForceSegment)
          << "pair " << p;
    }
  }
  return record;
}

/// The plain per-grain sums, one pair at a time in list order: force on each grain and the sum of
/// the tangential forces of its pairs (its torque is -R times that).
GrainForce plain_grain_forces(const NeighborList& l, std::size_t n, bool friction) {
  GrainForce sums{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0),
                  std::vector<double>(n, 0.0)};
  for (std::size_t p = 0; p < l.pairs(); ++p) {
    const std::size_t i = l.pair_i[p], j = l.pair_j[p];
    sums.fx[j] += l.fx[p];
    sums.fy[j] += l.fy[p];
    sums.fx[i] -= l.fx[p];
    sums.fy[i] -= l.fy[p];
    if (friction) {
      sums.ft[i] += l.ft[p];
      sums.ft[j] += l.ft[p];
    }
  }
  return sums;
}

TEST(KernelReference, SegmentSumsMatchPlainForceSums) {
  // The pair pass's per-grain sums (within force segments) and the far list together give each
  // grain its whole pair force, as a plain loop over the pairs does.
  for (bool friction : {true, false}) {
    Simulation sim = sheared_packing(friction);
    sim.recompute_forces();
    const NeighborList& l = sim.list;
    const std::size_t n = sim.grains.size();
    ASSERT_GT(n, kForceSegment) << "the scene must span more than one segment";
    const GrainForce plain = plain_grain_forces(l, n, friction);
    const std::vector<double>&fx = plain.fx, &fy = plain.fy, &ft = plain.ft;
    std::size_t crossing = 0;
    for (std::size_t p = 0; p < l.pairs(); ++p) {
      crossing += l.pair_i[p] / kForceSegment != l.pair_j[p] / kForceSegment ? 1 : 0;
    }
    ASSERT_GT(crossing, 10u) << "the scene must have pairs between segments";
    EXPECT_EQ(l.far_grain.size(), crossing);
    // Every far pair's record holds its force, and the index by j names each record once, in
    // ascending pair order per grain.
    ASSERT_TRUE(l.stores_pair_forces());
    const std::vector<std::int64_t> record = far_records_by_pair(l);
    const std::size_t width = l.far_record_size();
    std::vector<std::pair<std::int32_t, std::int64_t>> by_j;
    for (std::size_t p = 0; p < l.pairs(); ++p) {
      if (record[p] < 0) continue;
      const double* f = l.far_force.data() + width * static_cast<std::size_t>(record[p]);
      ASSERT_EQ(f[0], l.fx[p]) << "pair " << p;
      ASSERT_EQ(f[1], l.fy[p]) << "pair " << p;
      if (friction) {
        ASSERT_EQ(f[2], l.ft[p]) << "pair " << p;
      }
      by_j.emplace_back(l.pair_j[p], record[p]);
    }
    std::stable_sort(by_j.begin(), by_j.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    ASSERT_EQ(by_j.size(), l.far_slot.size());
    for (std::size_t k = 0; k < by_j.size(); ++k) {
      ASSERT_EQ(l.far_grain[k], by_j[k].first) << "far entry " << k;
      ASSERT_EQ(l.far_slot[k], by_j[k].second) << "far entry " << k;
    }
    const GrainForce got = engine_grain_forces(l, n, friction);
    double scale = 0, worst = 0;
    for (std::size_t g = 0; g < n; ++g) {
      scale = std::max({scale, std::fabs(fx[g]), std::fabs(fy[g])});
      worst = std::max({worst, std::fabs(got.fx[g] - fx[g]), std::fabs(got.fy[g] - fy[g]),
                        std::fabs(got.ft[g] - ft[g])});
    }
    EXPECT_LT(worst, 1e-12 * scale) << (friction ? "frictional" : "frictionless");
  }
}

TEST(KernelReference, SegmentSumsDoNotDependOnTheSplit) {
  // Threads take runs of whole segments: however the segments are shared out, every pair force
  // and every grain sum comes out the same, to the bit, and index_pairs (a checkpoint load)
  // recomputes the same sums from the stored forces.
  for (bool friction : {true, false}) {
    NeighborList one_thread;
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      Simulation sim = sheared_packing(friction);
      const Simulation start = sim;
      sim.recompute_forces();
      const NeighborList whole = sim.list;
      if (threads == 1) one_thread = whole;
      for (std::size_t k = 0; k < sim.grains.size(); ++k) {
        ASSERT_EQ(whole.near_fx[k], one_thread.near_fx[k]) << "grain " << k << ", " << threads;
        ASSERT_EQ(whole.near_fy[k], one_thread.near_fy[k]) << "grain " << k << ", " << threads;
      }
      // One call per segment, the last first: any order of the segments.
      Grains& g = sim.grains;
      NeighborList& l = sim.list;
      l.spring = start.list.spring;
      const PairForceInput in = pair_force_input(g, l);
      const PairForceOutput out = pair_force_output(l);
      const SegmentSums sums = segment_sums(l);
      const std::size_t n = g.size(), segments = force_segment_count(n);
      PassScratch scratch;
      scratch.ensure_rings(
          1, pair_ring_size(l.row_start.data(), n),
          l.far_record_size() * segment_term_records(l.far_start.data(), segments));
      const PairForceRing ring = scratch.ring(0);
      std::fill(l.far_force.begin(), l.far_force.end(), -1.0);
      for (std::size_t s = segments; s-- > 0;) {
        if (friction)
          compute_segment_forces<FrictionalLaw, double, false>(
              sim.box, sim.parameters().law, sim.parameters().dt, in, out, l.row_start.data(), n, s,
              s + 1, sums, ring);
        else
          compute_segment_forces<FrictionlessLaw, double, false>(
              sim.box, sim.parameters().law, sim.parameters().dt, in, out, l.row_start.data(), n, s,
              s + 1, sums, ring);
      }
      for (std::size_t p = 0; p < l.pairs(); ++p) {
        ASSERT_EQ(l.fx[p], whole.fx[p]) << "pair " << p;
        ASSERT_EQ(l.fy[p], whole.fy[p]) << "pair " << p;
      }
      for (std::size_t k = 0; k < n; ++k) {
        ASSERT_EQ(l.near_fx[k], whole.near_fx[k]) << "grain " << k << ", " << threads;
        ASSERT_EQ(l.near_fy[k], whole.near_fy[k]) << "grain " << k << ", " << threads;
        if (friction) {
          ASSERT_EQ(l.near_ft[k], whole.near_ft[k]) << "grain " << k;
        }
      }
      const std::vector<std::int64_t> record = far_records_by_pair(whole);
      const std::size_t width = whole.far_record_size();
      for (std::size_t p = 0; p < l.pairs(); ++p) {
        if (record[p] < 0) continue;
        for (std::size_t c = 0; c < width; ++c) {
          const std::size_t at = width * static_cast<std::size_t>(record[p]) + c;
          ASSERT_EQ(l.far_force[at], whole.far_force[at]) << "pair " << p << ", " << threads;
        }
      }
      // Restored from the stored pair forces, as the pair pass forms them.
      NeighborList restored = whole;
      std::fill(restored.near_fx.begin(), restored.near_fx.end(), 0.0);
      std::fill(restored.far_force.begin(), restored.far_force.end(), 0.0);
      restored.far_slot.clear();
      restored.index_pairs(g);
      restored.sum_stored_forces(n);
      for (std::size_t k = 0; k < n; ++k) {
        ASSERT_EQ(restored.near_fx[k], whole.near_fx[k]) << "grain " << k;
        ASSERT_EQ(restored.near_fy[k], whole.near_fy[k]) << "grain " << k;
        if (friction) {
          ASSERT_EQ(restored.near_ft[k], whole.near_ft[k]) << "grain " << k;
        }
      }
      ASSERT_EQ(restored.far_slot.size(), whole.far_slot.size());
      for (std::size_t k = 0; k < whole.far_slot.size(); ++k)
        ASSERT_EQ(restored.far_slot[k], whole.far_slot[k]);
      for (std::size_t p = 0; p < l.pairs(); ++p) {
        if (record[p] < 0) continue;
        for (std::size_t c = 0; c < width; ++c) {
          const std::size_t at = width * static_cast<std::size_t>(record[p]) + c;
          ASSERT_EQ(restored.far_force[at], whole.far_force[at]) << "pair " << p;
        }
      }
    }
  }
  omp_set_num_threads(1);
}

TEST(KernelReference, StoringPairForcesLeavesTheStepUnchanged) {
  // The step keeps pair forces only in its rings; a list asked to store them gets the same
  // forces, so every state after any number of steps (rebuilds, re-sorts and sampled steps
  // among them) is the same to the bit.
  for (bool friction : {true, false}) {
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      Simulation stored = sheared_packing(friction);
      Simulation kept = stored;
      SimulationParameters p = kept.parameters();
      p.store_pair_forces = false;
      kept.set_parameters(p);
      kept.list.build(kept.grains, kept.box, p.law, false);  // a list without pair forces
      stored.list.build(stored.grains, stored.box, p.law, false);
      stored.recompute_forces();
      kept.recompute_forces();
      ASSERT_TRUE(stored.list.stores_pair_forces());
      ASSERT_FALSE(kept.list.stores_pair_forces());
      ASSERT_TRUE(kept.list.fx.empty());
      const std::int64_t builds = stored.list.builds;
      for (int k = 0; k < 600; ++k) {
        stored.advance();
        kept.advance();
      }
      EXPECT_GT(stored.list.builds, builds) << "the steps should rebuild the list";
      ASSERT_EQ(stored.list.builds, kept.list.builds);
      for (std::size_t g = 0; g < stored.grains.size(); ++g) {
        ASSERT_EQ(stored.grains.id[g], kept.grains.id[g]) << "slot " << g;
        ASSERT_EQ(stored.grains.x[g], kept.grains.x[g]) << "slot " << g;
        ASSERT_EQ(stored.grains.y[g], kept.grains.y[g]) << "slot " << g;
        ASSERT_EQ(stored.grains.vx[g], kept.grains.vx[g]) << "slot " << g;
        ASSERT_EQ(stored.grains.vy[g], kept.grains.vy[g]) << "slot " << g;
        if (friction) {
          ASSERT_EQ(stored.grains.omega[g], kept.grains.omega[g]) << "slot " << g;
        }
      }
      ASSERT_EQ(stored.pending_pair_sums.virial_xy, kept.pending_pair_sums.virial_xy);
      ASSERT_EQ(stored.list.far_force.size(), kept.list.far_force.size());
      for (std::size_t k = 0; k < stored.list.far_slot.size(); ++k) {
        const std::size_t width = stored.list.far_record_size();
        const std::size_t at = width * static_cast<std::size_t>(stored.list.far_slot[k]);
        ASSERT_EQ(stored.list.far_force[at], kept.list.far_force[at]) << "far entry " << k;
      }
    }
  }
  omp_set_num_threads(1);
}

TEST(KernelReference, GrainPassMatchesScalarLeapfrog) {
  for (bool friction : {true, false}) {
    Simulation sim = sheared_packing(friction);
    const Simulation start = sim;
    const double dt = sim.parameters().dt;
    sim.advance();
    // The same step by hand: forces summed per grain, then kick, drift, wrap.
    const Grains& g0 = start.grains;
    const NeighborList& l = start.list;
    const LeesEdwardsBox& box = start.box;
    const GrainForce plain = plain_grain_forces(l, g0.size(), friction);
    const std::vector<double>&fx = plain.fx, &fy = plain.fy;
    double worst_x = 0, worst_v = 0;
    for (std::size_t k = 0; k < g0.size(); ++k) {
      // The slots are unchanged unless the step rebuilt with a re-sort; the fixture's state
      // rebuilds rarely, so compare by id.
      std::size_t s = 0;
      while (sim.grains.id[s] != g0.id[k]) ++s;
      double vx = g0.vx[k] + dt * fx[k] * g0.inv_mass[k];
      const double vy = g0.vy[k] + dt * fy[k] * g0.inv_mass[k];
      double x = g0.x[k] + dt * vx, y = g0.y[k] + dt * vy;
      LeesEdwardsBox after = box;
      after.offset = std::fmod(box.offset + box.shear_rate * box.height * dt, box.length);
      if (y >= box.height) {
        y -= box.height;
        x -= after.offset;
        vx -= box.shear_rate * box.height;
      } else if (y < 0) {
        y += box.height;
        x += after.offset;
        vx += box.shear_rate * box.height;
      }
      x -= box.length * std::floor(x / box.length);
      worst_x = std::max({worst_x, std::fabs(sim.grains.x[s] - x), std::fabs(sim.grains.y[s] - y)});
      worst_v =
          std::max({worst_v, std::fabs(sim.grains.vx[s] - vx), std::fabs(sim.grains.vy[s] - vy)});
      if (friction) {
        const double torque = -g0.radius[k] * plain.ft[k];
        const double w = g0.omega[k] + dt * torque * g0.inv_inertia[k];
        worst_v = std::max(worst_v, std::fabs(sim.grains.omega[s] - w));
      }
    }
    EXPECT_LT(worst_x, 1e-12) << (friction ? "frictional" : "frictionless");
    EXPECT_LT(worst_v, 1e-10) << (friction ? "frictional" : "frictionless");
  }
}

}  // namespace
}  // namespace shearcell
