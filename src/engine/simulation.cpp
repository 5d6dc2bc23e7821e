#include "src/engine/simulation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "kernels/grain_view.h"
#include "kernels/integrate.h"
#include "kernels/pair_loop.h"
#include "kernels/range_split.h"
#include "src/engine/kernel_arguments.h"
#include "src/engine/parallel_passes.h"
#include "src/engine/thread_team.h"

namespace shearcell {
namespace {

/// Thread t's share of [0, n), in blocks of 16 so SIMD loops (up to 16 float lanes) start
/// aligned (the grain-view refresh: no reduction, rare, so a static split).
std::pair<std::size_t, std::size_t> chunk(std::size_t n, int thread, int threads) {
  const auto [first, last] = split_range((n + 15) / 16, thread, threads);
  return {std::min(first * 16, n), std::min(last * 16, n)};
}

/// The pair pass of the current state. The pair loop reads the grains from the list's grain view,
/// which the grain pass writes as it moves them; `refresh` rewrites it from the grain arrays first,
/// for a state the grain pass did not leave (set-up, a rebuild that re-sorted, reset velocities).
PairSums run_pair_pass(const LeesEdwardsBox& box, const SimulationParameters& params,
                       Grains& grains, NeighborList& list, PassScratch& scratch, bool sample,
                       bool refresh) {
  const std::size_t grain_count = grains.size();
  if (refresh) {
    list.grain_view.resize(GrainView::stride(params.friction) * grain_count);
    ThreadTeam& team = ThreadTeam::shared();
    const int threads = team.threads();
    team.run(threads, [&](int t) {
      const auto [lo, hi] = chunk(grain_count, t, threads);
      if (params.friction)
        store_grain_view(list.grain_view.data(), lo, hi - lo, grains.x.data(), grains.y.data(),
                         grains.vx_est.data(), grains.vy_est.data(), grains.omega_est.data(),
                         grains.radius.data());
      else
        store_grain_view(list.grain_view.data(), lo, hi - lo, grains.x.data(), grains.y.data(),
                         grains.vx_est.data(), grains.vy_est.data());
    });
  }
  const PairForceInput in = pair_force_input(grains, list);
  const PairForceOutput out = pair_force_output(list);
  const SegmentSums sums = segment_sums(list);
  // The kernel for the scene's law and precision, with or without the stress sums.
  auto pass = [&]<class Law, class Real>() {
    const auto run = [&]<bool kSample>() {
      return run_pair_pass_units<Law, Real, kSample>(box, params.law, params.dt, in, out, sums,
                                                     list.row_start.data(), grain_count, scratch);
    };
    return sample ? run.template operator()<true>() : run.template operator()<false>();
  };
  const bool mixed = params.precision == Precision::Mixed;
  if (params.friction)
    return mixed ? pass.template operator()<FrictionalLaw, float>()
                 : pass.template operator()<FrictionalLaw, double>();
  return mixed ? pass.template operator()<FrictionlessLaw, float>()
               : pass.template operator()<FrictionlessLaw, double>();
}

}  // namespace

void Simulation::set_parameters(const SimulationParameters& p) {
  params_ = p;
  list.configure(p.skin, max_diameter(), p.friction, p.store_pair_forces);
  // Summed in ascending order, so the value does not depend on the slots' current permutation
  // (a resumed run must reproduce it bit for bit).
  std::vector<double> radii(grains.radius.begin(), grains.radius.end());
  std::sort(radii.begin(), radii.end());
  double area = 0;
  for (double r : radii) area += std::numbers::pi * r * r;
  grain_area_ = area;
}

double Simulation::max_diameter() const {
  if (grains.size() == 0) return 1.0;
  return 2.0 * *std::max_element(grains.radius.begin(), grains.radius.end());
}
double Simulation::min_diameter() const {
  if (grains.size() == 0) return 1.0;
  return 2.0 * *std::min_element(grains.radius.begin(), grains.radius.end());
}

double Simulation::packing_fraction() const {
  return grain_area_ / (box.length * box.height);
}

void Simulation::prime() {
  set_parameters(params_);
  list.build(grains, box, params_.law, true);
  // No acceleration is known yet: the first pair pass sees the velocities as they are.
  grains.vx_est = grains.vx;
  grains.vy_est = grains.vy;
  grains.omega_est = grains.omega;
  estimates_in_view_ = false;  // set afresh from v, not taken from the view
  sample_pending = step % params_.sample_interval == 0;
  recompute_forces();
}

void Simulation::recompute_forces() {
  // The arrays are the state here: after a step they hold stale estimates until synced, and a
  // caller that changed the state without syncing first would get forces of a mixed state.
  if (estimates_in_view_)
    throw std::logic_error(
        "Simulation::recompute_forces: the velocity estimates are still in the grain view; call "
        "sync_velocity_estimates() before changing the state");
  compute_pair_forces(sample_pending);
}

void Simulation::compute_pair_forces(bool sample) {
  pending_pair_sums = run_pair_pass(box, params_, grains, list, scratch_, sample, true);
  estimates_in_view_ = false;
}

void Simulation::sync_velocity_estimates() {
  if (!estimates_in_view_) return;
  const std::size_t n = grains.size();
  const double* view = list.grain_view.data();
  const bool rotation = grains.rotates();
  const std::size_t stride = GrainView::stride(params_.friction);  // as the grain pass wrote it
  const auto copy = [&](int, std::size_t lo, std::size_t hi) {
    for (std::size_t g = lo; g < hi; ++g) {
      const double* record = view + stride * g;
      grains.vx_est[g] = record[GrainView::kVx];
      grains.vy_est[g] = record[GrainView::kVy];
      if (rotation) grains.omega_est[g] = record[GrainView::kOmega];
    }
  };
  ThreadTeam& team = ThreadTeam::shared();
  team.run_split(team.threads(), n, copy);
  estimates_in_view_ = false;
}

void Simulation::advance(const std::function<void(const Sample&)>& on_sample) {
  const double dt = params_.dt;
  // The cell's deformation over this step, from the filtered stress of the samples so far.
  double scale_x = 1.0, scale_y = 1.0;
  auto servo_rate = [&](double measured, double cap) {
    return std::clamp(params_.servo_gain * (measured - 1.0), -cap, cap);
  };
  switch (control) {
    case CellControl::Fixed:
      break;
    case CellControl::NormalStress:
      scale_y = std::exp(servo_rate(filtered_stress_yy, params_.normal_stress_rate_cap) * dt);
      break;
    case CellControl::IsotropicPressure:
      // A dilute gas carries no pressure to servo on: compress it at a fixed rate first.
      scale_x = scale_y = std::exp((filtered_pressure < 0.1
                                        ? -params_.compression_rate
                                        : servo_rate(filtered_pressure, params_.servo_rate_cap)) *
                                   dt);
      break;
    case CellControl::IsotropicCompression: {
      const double phi = grain_area_ / (box.length * box.height);
      if (phi < params_.target_packing) {
        // The last step lands exactly on the target packing.
        scale_x = scale_y = std::max(std::exp(-params_.compression_rate * dt),
                                     std::sqrt(phi / params_.target_packing));
      }
      break;
    }
  }
  LeesEdwardsBox after = box;
  after.length *= scale_x;
  after.height *= scale_y;
  after.offset = box.offset * scale_x + box.shear_rate * box.height * dt;
  after.offset -= after.length * std::floor(after.offset / after.length);
  if (after.offset >= after.length) after.offset = 0.0;

  const GrainPassControl c{
      box,     after,   dt,
      scale_x, scale_y, velocity_decay_time > 0 ? std::exp(-dt / velocity_decay_time) : 1.0};
  const std::size_t n = grains.size();
  // The grain pass writes the view the next pair pass reads (rewritten if a re-sort comes between).
  list.grain_view.resize(GrainView::stride(params_.friction) * n);
  const GrainPassInput in = grain_pass_input(grains, list);
  GrainPassState s = grain_pass_state(grains, list);
  if (!params_.track_displacement_y) s.displacement_y = nullptr;
  const bool sample = sample_pending;
  GrainSums g;
  if (params_.friction)
    g = sample ? run_grain_pass_units<true, true>(c, in, s, n, scratch_)
               : run_grain_pass_units<true, false>(c, in, s, n, scratch_);
  else
    g = sample ? run_grain_pass_units<false, true>(c, in, s, n, scratch_)
               : run_grain_pass_units<false, false>(c, in, s, n, scratch_);
  estimates_in_view_ = true;
  crossings += g.crossings;

  Sample completed;
  if (sample) {
    const double area = box.length * box.height;
    const PairSums& p = pending_pair_sums;
    completed.step = step;
    completed.time = time;
    completed.strain = strain;
    completed.length = box.length;
    completed.height = box.height;
    completed.offset = box.offset;
    completed.stress_xx = (p.virial_xx + g.kinetic_xx) / area;
    completed.stress_xy = (p.virial_xy + g.kinetic_xy) / area;
    completed.stress_yx = (p.virial_yx + g.kinetic_xy) / area;
    completed.stress_yy = (p.virial_yy + g.kinetic_yy) / area;
    completed.packing_fraction = grain_area_ / area;
    completed.coordination = 2.0 * static_cast<double>(p.contacts) / static_cast<double>(n);
    completed.kinetic_energy = g.kinetic_energy / static_cast<double>(n);
    completed.velocity_fluctuation = std::sqrt(g.fluctuation_sq / static_cast<double>(n));
    // First-order low-pass over servo_filter_time: the servo sees the stress of the last few
    // contact times, not the noise of one step.
    const double weight = 1.0 - std::exp(-params_.sample_interval * dt / params_.servo_filter_time);
    filtered_stress_yy += weight * (completed.stress_yy - filtered_stress_yy);
    filtered_pressure +=
        weight * (0.5 * (completed.stress_xx + completed.stress_yy) - filtered_pressure);
  }

  list.strain_since_build += box.shear_rate * dt;
  list.servo_log_since_build += std::fabs(std::log(scale_x)) + std::fabs(std::log(scale_y));
  strain += box.shear_rate * dt;
  box = after;
  ++step;
  time += dt;
  const bool rebuild = rebuild_scheduled_ || list.needs_rebuild(g.max_skin_displacement_sq);
  const bool sort = rebuild && (sort_scheduled_ || list.builds % params_.sort_interval == 0);
  if (rebuild) {
    // A re-sort permutes every grain array, the velocity estimates among them.
    if (sort) sync_velocity_estimates();
    list.build(grains, box, params_.law, sort);
    rebuild_scheduled_ = sort_scheduled_ = false;
  }
  sample_pending = step % params_.sample_interval == 0;
  // A re-sort moved the grains to new slots: the view is then rewritten in the new order.
  pending_pair_sums = run_pair_pass(box, params_, grains, list, scratch_, sample_pending, sort);
  if (sample && on_sample) on_sample(completed);
}

void Simulation::gather_forces(AlignedVector<double>& fx, AlignedVector<double>& fy,
                               AlignedVector<double>& torque) const {
  const std::size_t n = grains.size();
  fx.assign(n, 0.0);
  fy.assign(n, 0.0);
  torque.assign(n, 0.0);
  // Same summation order as integrate_grains (near sum, then the far terms in list order), so
  // v(n) here equals the one the integrator forms.
  for (std::size_t g = 0; g < n; ++g) {
    fx[g] = list.near_fx[g];
    fy[g] = list.near_fy[g];
    if (params_.friction) torque[g] = list.near_ft[g];
  }
  const std::size_t record = list.far_record_size();
  for (std::size_t k = 0; k < list.far_grain.size(); ++k) {
    const std::int32_t g = list.far_grain[k];
    const double* f = list.far_force.data() + record * static_cast<std::size_t>(list.far_slot[k]);
    fx[g] += f[0];
    fy[g] += f[1];
    if (params_.friction) torque[g] += f[2];
  }
  for (std::size_t g = 0; g < n; ++g) torque[g] *= -grains.radius[g];
}

void Simulation::full_step_velocities(AlignedVector<double>& vx, AlignedVector<double>& vy,
                                      AlignedVector<double>& omega) const {
  AlignedVector<double> fx, fy, torque;
  gather_forces(fx, fy, torque);
  const std::size_t n = grains.size();
  const double half_dt = 0.5 * params_.dt;
  vx.resize(n);
  vy.resize(n);
  omega.assign(n, 0.0);
  for (std::size_t g = 0; g < n; ++g) {
    vx[g] = grains.vx[g] + half_dt * fx[g] * grains.inv_mass[g];
    vy[g] = grains.vy[g] + half_dt * fy[g] * grains.inv_mass[g];
    if (params_.friction) omega[g] = grains.omega[g] + half_dt * torque[g] * grains.inv_inertia[g];
  }
}

}  // namespace shearcell
