#pragma once
// The engine's state and its time step. Units inside: mean diameter d, 2D density rho and imposed
// normal stress P, so t_i = 1 and gamma_dot = I. The driver (run_driver.h) chooses the phase
// (preparation, shear) by setting the cell control; this class only advances the state.
#include <cstdint>
#include <functional>
#include <string>

#include "kernels/contact_law.h"
#include "kernels/lees_edwards.h"
#include "kernels/pair_loop.h"
#include "src/core/grains.h"
#include "src/engine/neighbor_list.h"
#include "src/engine/parallel_passes.h"

namespace shearcell {

enum class Precision { Double, Mixed };

/// How the cell deforms during a step.
enum class CellControl : std::int64_t {
  Fixed = 0,                 ///< L and H fixed (constant volume; the offset still advances)
  NormalStress = 1,          ///< H follows dH/dt / H = k_p (sigma_yy - P) / P (L fixed)
  IsotropicPressure = 2,     ///< L and H follow the mean pressure (preparation)
  IsotropicCompression = 3,  ///< L and H shrink at a fixed rate (preparation to a packing)
};

/// One sample of the stress and the other instantaneous observables at a step (units d, rho, P).
struct Sample {
  std::int64_t step = 0;
  double time = 0, strain = 0;
  double length = 0, height = 0, offset = 0;
  double stress_xx = 0, stress_xy = 0, stress_yx = 0, stress_yy = 0;  ///< contact + kinetic
  double packing_fraction = 0, coordination = 0;
  double kinetic_energy = 0;        ///< per grain, fluctuating translation + rotation
  double velocity_fluctuation = 0;  ///< RMS of v - gamma_dot (y - H/2) e_x
};

struct SimulationParameters {
  ContactParameters law;
  bool friction = true;
  Precision precision = Precision::Double;
  double dt = 1e-3;
  double skin = 0.3;
  std::int64_t sort_interval = 10;   ///< list builds between re-sorts
  std::int64_t sample_interval = 5;  ///< steps between stress samples (servo and observables)
  double servo_gain = 2e-3;          ///< k_p t_i
  double servo_filter_time = 0.25;   ///< t_i, time constant of the sigma_yy filter
  double servo_rate_cap = 1e-2;      ///< preparation: |dL/dt / L| = |dH/dt / H| at most this, 1/t_i
  /// Shear: |dH/dt / H| at most this, 1/t_i. Set high enough that it clips only rare jammed
  /// bursts: sigma_yy cannot fall below 0 but can exceed P many times over, so a cap that clips
  /// often clips only excesses and biases the mean sigma_yy above P.
  double normal_stress_rate_cap = 0.1;
  double compression_rate = 1e-2;  ///< preparation: compression rate of a dilute packing, 1/t_i
  double target_packing = 0.8;     ///< IsotropicCompression stops shrinking here
  /// Accumulate grains.displacement_y (the MSD and saved frames read it); off, the grain pass
  /// skips the array and it stays as it was.
  bool track_displacement_y = true;
  /// Keep every pair's force from the last pair pass in the list (NeighborList::fx, fy, ft), for
  /// tests and diagnostics; off, the pair pass keeps them only in cache until they are summed.
  bool store_pair_forces = true;
};

class Simulation {
 public:
  Simulation() = default;
  void set_parameters(const SimulationParameters& p);
  const SimulationParameters& parameters() const { return params_; }

  Grains grains;
  NeighborList list;
  LeesEdwardsBox box;
  CellControl control = CellControl::Fixed;
  double velocity_decay_time = 0;  ///< > 0: viscous damping of velocities (preparation)

  std::int64_t step = 0;
  double time = 0;
  double strain = 0;              ///< accumulated gamma_dot dt
  double filtered_stress_yy = 0;  ///< sigma_yy low-pass, drives the normal-stress servo
  double filtered_pressure = 0;   ///< (sigma_xx + sigma_yy) / 2 low-pass (preparation)
  bool sample_pending = false;    ///< the last pair pass computed contact sums for a sample
  PairSums pending_pair_sums;
  std::int64_t crossings = 0;

  /// Builds the list and computes the pair forces of the current state (after set-up or a load).
  void prime();
  /// Advances one step; calls on_sample when a stress sample completes.
  void advance(const std::function<void(const Sample&)>& on_sample = {});
  /// Full-step velocities v(n) (not stored in the state: the leapfrog keeps v(n - 1/2)).
  void full_step_velocities(AlignedVector<double>& vx, AlignedVector<double>& vy,
                            AlignedVector<double>& omega) const;
  /// Makes the next step rebuild the list (and re-sort when asked) whether or not the skin test
  /// asks for it. Rebuilds belong between the grain pass and the pair pass: building between steps
  /// would discard the pair forces the next grain pass needs.
  void schedule_rebuild(bool sort) {
    rebuild_scheduled_ = true;
    sort_scheduled_ = sort;
  }
  /// Recomputes the pair forces of the current state, e.g. after the velocities were reset. The
  /// grain arrays are the state, the velocity estimates included: after a step, call
  /// sync_velocity_estimates() before changing them (std::logic_error otherwise). A pair pass
  /// advances every tangential spring by one step from its current value, and the step's own pair
  /// pass already did for this state: after a step the springs so advance twice, the second time
  /// with the new velocities (the run driver does this once, when shear starts, at the settled
  /// velocities of the preparation's end).
  void recompute_forces();
  /// Copies the velocity estimates v~ (grains.vx_est, vy_est, omega_est) back from the grain view.
  /// A step writes them to the view only (the pair pass reads nothing else), so after advance()
  /// the arrays are stale until this is called: call it before reading them or changing some of
  /// them. Checkpoints and re-sorts call it themselves. Cheap, and a no-op when already in sync.
  void sync_velocity_estimates();

  double packing_fraction() const;
  double max_diameter() const;
  double min_diameter() const;

 private:
  void compute_pair_forces(bool sample);
  void gather_forces(AlignedVector<double>& fx, AlignedVector<double>& fy,
                     AlignedVector<double>& torque) const;
  SimulationParameters params_;
  double grain_area_ = 0;
  bool rebuild_scheduled_ = false, sort_scheduled_ = false;
  bool estimates_in_view_ = false;  ///< grains.*_est lag the view (written by the last grain pass)
  PassScratch scratch_;             ///< work shares and per-unit reductions of the two passes
};

}  // namespace shearcell
