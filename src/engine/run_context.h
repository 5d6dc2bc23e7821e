#pragma once
// What every operation of a run (run_driver.cpp) shares: the scene, the options, the engine state
// and the run's random generator, with the checkpoint fields of the engine state; the phases of a
// run; and the running sums of stress samples that observable rows and the measured window keep.
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include "src/engine/run_driver.h"
#include "src/engine/scene.h"
#include "src/engine/simulation.h"

namespace shearcell {

enum class Phase : std::int64_t { Prepare = 0, Steady = 1, Measure = 2, Done = 3 };
const char* phase_name(Phase p);

/// Running sums of the samples of one observable row, or of the measured window.
struct SampleSums {
  double count = 0, stress_xx = 0, stress_xy = 0, stress_yx = 0, stress_yy = 0, packing = 0,
         coordination = 0, kinetic = 0, fluctuation_sq = 0, height = 0;
  void add(const Sample& s) {
    count += 1;
    stress_xx += s.stress_xx;
    stress_xy += s.stress_xy;
    stress_yx += s.stress_yx;
    stress_yy += s.stress_yy;
    packing += s.packing_fraction;
    coordination += s.coordination;
    kinetic += s.kinetic_energy;
    fluctuation_sq += s.velocity_fluctuation * s.velocity_fluctuation;
    height += s.height;
  }
  template <class A>
  void visit(A& a, const std::string& p) {
    a.real(p + "count", count);
    a.real(p + "stress_xx", stress_xx);
    a.real(p + "stress_xy", stress_xy);
    a.real(p + "stress_yx", stress_yx);
    a.real(p + "stress_yy", stress_yy);
    a.real(p + "packing", packing);
    a.real(p + "coordination", coordination);
    a.real(p + "kinetic", kinetic);
    a.real(p + "fluctuation_sq", fluctuation_sq);
    a.real(p + "height", height);
  }
};

struct RunContext {
  RunContext(const SceneConfig& config, const RunOptions& run_options);

  Scene scene;
  RunOptions options;
  int threads = 1;  ///< the team's size (omp_get_max_threads after the rule of run_driver.h)
  Simulation sim;
  std::mt19937_64 rng;
  /// The window length the measured window was laid out with when it opened (run.measure_strain
  /// then): its blocks' width, the MSD's lags, the snapshots' spacing. A window lengthened on
  /// resume keeps it; the checkpoint stores it only when it differs from run.measure_strain.
  double window_layout_strain;
  /// While a checkpoint loads: the window length it was written with (its run.measure_strain),
  /// to which the analyses rebuild their layout before reading their fields.
  double window_loaded_strain;

  /// The engine's state and the generator's: every field a continuation needs beside the
  /// operations'.
  template <class A>
  void visit(A& a);
  /// Before a checkpoint is loaded: the arrays, not an earlier grain view, are the state.
  void prepare_load();
  /// After: refuses (InputError naming `file`) a state that does not fit the scene; indexes the
  /// pairs.
  void check_loaded(const std::string& file);
};

template <class A>
void RunContext::visit(A& a) {
  Grains& g = sim.grains;
  auto arrays = g.real_arrays();
  const auto names = Grains::real_array_names();
  for (std::size_t k = 0; k < arrays.size(); ++k)
    a.reals(std::string("grains/") + names[k], *arrays[k]);
  a.integers("grains/id", g.id);
  NeighborList& l = sim.list;
  a.integers("list/pair_i", l.pair_i);
  a.integers("list/pair_j", l.pair_j);
  a.reals("list/damping", l.damping);
  a.reals("list/spring", l.spring);
  // The forces the next grain pass adds up (the per-pair forces are not kept: NeighborList).
  a.reals("list/near_fx", l.near_fx);
  a.reals("list/near_fy", l.near_fy);
  a.reals("list/near_ft", l.near_ft);
  a.reals("list/far_force", l.far_force);
  a.real("list/strain_since_build", l.strain_since_build);
  a.real("list/servo_log_since_build", l.servo_log_since_build);
  a.integer("list/builds", l.builds);
  a.real("box/length", sim.box.length);
  a.real("box/height", sim.box.height);
  a.real("box/offset", sim.box.offset);
  a.real("box/shear_rate", sim.box.shear_rate);
  a.integer("sim/control", sim.control);
  a.real("sim/velocity_decay_time", sim.velocity_decay_time);
  a.integer("sim/step", sim.step);
  a.real("sim/time", sim.time);
  a.real("sim/strain", sim.strain);
  a.real("sim/filtered_stress_yy", sim.filtered_stress_yy);
  a.real("sim/filtered_pressure", sim.filtered_pressure);
  std::int64_t pending = sim.sample_pending;
  a.integer("sim/sample_pending", pending);
  sim.sample_pending = pending != 0;
  PairSums& ps = sim.pending_pair_sums;
  a.real("sim/pending_virial_xx", ps.virial_xx);
  a.real("sim/pending_virial_xy", ps.virial_xy);
  a.real("sim/pending_virial_yx", ps.virial_yx);
  a.real("sim/pending_virial_yy", ps.virial_yy);
  a.integer("sim/pending_contacts", ps.contacts);
  a.integer("sim/crossings", sim.crossings);
  std::string rng_text;
  if constexpr (!A::kLoading) {
    std::ostringstream s;
    s << rng;
    rng_text = s.str();
  }
  if constexpr (A::kLoading) {
    if (a.has_real("driver/window_layout_strain"))
      a.real("driver/window_layout_strain", window_layout_strain);
  } else if (window_layout_strain != scene.config.run.measure_strain) {
    a.real("driver/window_layout_strain", window_layout_strain);
  }
  a.text("driver/rng", rng_text);
  if constexpr (A::kLoading) {
    std::istringstream s(rng_text);
    s >> rng;
  }
}

}  // namespace shearcell
