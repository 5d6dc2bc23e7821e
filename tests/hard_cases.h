#pragma once
// Checks shared by tests/test_hard_cases.cpp, tests/test_energy.cpp and
// tests/slow/test_hard_cases_slow.cpp: run a scene through the executable, then read back what it
// wrote and verify that it stayed numerically sound (finite, bounded overlaps, every grain once and
// inside the cell, sigma_yy servoed to P); and an elastic frictionless gas whose total energy the
// integrator must conserve.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "cli_helpers.h"
#include "engine_fixtures.h"
#include "kernels/lees_edwards.h"
#include "src/engine/block_statistics.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell::testing {

/// A small pressure-controlled scene (H = 8 d, L = 10 d, about 80 grains, I = 0.1, frictional)
/// with frames over the measured window and no analyses. Cases change it with --set.
inline const char* kHardCaseScene = R"(
[cell]
height = 8.0
aspect = 1.25
[flow]
inertial_number = 0.1
[run]
steady_strain = 2.0
measure_strain = 20.0
[output]
frame_interval = 0.5
checkpoint_minutes = 100.0
[analysis]
msd = false
vortices = false
)";

/// What a finished run wrote, reduced to the figures the hard cases assert on.
struct HardCaseResult {
  bool ran = false;
  std::map<std::string, double> summary;
  std::int64_t grains = 0, frames = 0;
  double max_overlap = 0;   ///< largest overlap over all frames and pairs, in mean diameters
  double mean_overlap = 0;  ///< mean overlap of the touching pairs of the frames, in mean diameters
  double min_height = 0, max_height = 0;  ///< cell height over the whole run, in d
  double min_height_measured = 0, max_height_measured = 0;  ///< over the measured window
  double wall_seconds = 0;
};

/// Two-sided 99.8 % quantile of Student's t with `dof` degrees of freedom (B blocks give B - 1).
/// The block standard error of B block means makes (mean - P) / err a t variable with B - 1
/// degrees of freedom when the blocks are independent, so |mean - P| <= t err fails a correct servo
/// once in 500 cases.
inline double student_t_998(int dof) {
  if (dof >= 24) return 3.467;
  if (dof >= 19) return 3.579;
  if (dof >= 14) return 3.787;
  if (dof >= 9) return 4.297;
  return 7.173;  // 4 degrees of freedom: 5 blocks, the fewest the driver uses
}

/// Runs `shearcell run` on `scene` with `sets` (--set ... fragments) on one thread, and checks
/// everything a sound run must satisfy whatever the physics: exit 0; every number finite; ids
/// 0..N-1 once each; every frame holds N grains inside [0, L) x [0, H) with an offset in [0, L); no
/// grain left at the zero-filled position of an id that no slot carried. Returns the figures for
/// the case-specific bounds.
inline HardCaseResult run_hard_case(const std::string& name, const std::string& sets,
                                    const std::string& scene = kHardCaseScene) {
  HardCaseResult out;
  const auto dir = fresh_directory("hard-" + name);
  const RemoveOnExit cleanup(dir);
  write_text(dir / "scene.toml", scene);
  const auto start = std::chrono::steady_clock::now();
  const auto r = shearcell("run '" + (dir / "scene.toml").string() + "' --out '" +
                               (dir / "out").string() + "' --quiet --threads 1 " + sets,
                           dir);
  out.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.status, 0) << name << ": " << r.err;
  if (r.status != 0) return out;
  out.summary = io::SummaryJson::read_numbers(dir / "out" / "summary.json");
  for (const char* key : {"pressure_ratio", "pressure_ratio_err", "effective_friction",
                          "packing_fraction", "coordination", "cell_height", "cell_length",
                          "inertial_number", "steps", "velocity_fluctuation", "timestep"}) {
    EXPECT_TRUE(out.summary.count(key) && std::isfinite(out.summary.at(key)))
        << name << ": summary " << key;
  }

  const io::H5mdReader reader(dir / "out" / "run.h5");
  const std::int64_t n = reader.grain_count();
  out.grains = n;
  EXPECT_EQ(static_cast<double>(n), out.summary["grains"]) << name;
  std::vector<std::int64_t> ids = reader.ids();
  std::sort(ids.begin(), ids.end());
  std::vector<std::int64_t> expected(static_cast<std::size_t>(n));
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_EQ(ids, expected) << name << ": ids are not 0..N-1, each once";
  const std::vector<double> d = reader.diameters();
  const double mean_d = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(n);

  out.frames = reader.frame_count();
  EXPECT_GE(out.frames, 5) << name;
  double overlap_sum = 0;
  std::int64_t touching = 0;
  for (std::int64_t f = 0; f < out.frames; ++f) {
    const io::H5mdFrame fr = reader.read_frame(f);
    const double length = fr.edges[0][0], offset = fr.edges[1][0], height = fr.edges[1][1];
    if (!(std::isfinite(length) && std::isfinite(offset) && std::isfinite(height))) {
      ADD_FAILURE() << name << " frame " << f << ": non-finite cell";
      return out;
    }
    EXPECT_GE(offset, 0.0) << name << " frame " << f;
    EXPECT_LT(offset, length) << name << " frame " << f;
    for (const auto* v : {&fr.x, &fr.y, &fr.vx, &fr.vy, &fr.omega}) {
      if (v->size() != static_cast<std::size_t>(n)) {
        ADD_FAILURE() << name << " frame " << f << ": " << v->size() << " values for " << n
                      << " grains";
        return out;
      }
    }
    int outside = 0, non_finite = 0, blank = 0;
    for (std::int64_t g = 0; g < n; ++g) {
      const double x = fr.x[g], y = fr.y[g];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(fr.vx[g]) ||
          !std::isfinite(fr.vy[g]) || !std::isfinite(fr.omega[g]))
        ++non_finite;
      if (!(x >= 0.0 && x < length && y >= 0.0 && y < height)) ++outside;
      if (x == 0.0 && y == 0.0 && fr.vx[g] == 0.0 && fr.vy[g] == 0.0) ++blank;
    }
    EXPECT_EQ(non_finite, 0) << name << " frame " << f;
    EXPECT_EQ(outside, 0) << name << " frame " << f << ": grains outside [0, L) x [0, H)";
    EXPECT_EQ(blank, 0) << name << " frame " << f
                        << ": an id no grain carried (lost or duplicated grain)";
    const LeesEdwardsBox box{length, height, offset, 0.0};
    for (std::int64_t i = 0; i < n; ++i) {
      for (std::int64_t j = i + 1; j < n; ++j) {
        const PairSeparation s = separation(box, fr.x[i], fr.y[i], fr.x[j], fr.y[j]);
        const double overlap = 0.5 * (d[i] + d[j]) - std::hypot(s.dx, s.dy);
        if (overlap <= 0) continue;
        out.max_overlap = std::max(out.max_overlap, overlap / mean_d);
        overlap_sum += overlap / mean_d;
        ++touching;
      }
    }
  }
  out.mean_overlap = touching > 0 ? overlap_sum / static_cast<double>(touching) : 0.0;

  // Every observable row of every phase is finite; the cell height stays positive and bounded.
  for (const std::string& obs : reader.observable_names()) {
    const io::H5mdObservable o = reader.read_observable(obs);
    const auto bad =
        std::count_if(o.value.begin(), o.value.end(), [](double v) { return !std::isfinite(v); });
    EXPECT_EQ(bad, 0) << name << ": observable " << obs << " holds non-finite values";
  }
  const io::H5mdObservable h = reader.read_observable("cell_height");
  const io::H5mdObservable phase = reader.read_observable("phase");
  out.min_height = out.min_height_measured = INFINITY;
  out.max_height = out.max_height_measured = 0;
  for (std::size_t k = 0; k < h.value.size(); ++k) {
    out.min_height = std::min(out.min_height, h.value[k]);
    out.max_height = std::max(out.max_height, h.value[k]);
    if (k < phase.value.size() && phase.value[k] == 2.0) {
      out.min_height_measured = std::min(out.min_height_measured, h.value[k]);
      out.max_height_measured = std::max(out.max_height_measured, h.value[k]);
    }
  }
  out.ran = true;
  std::printf(
      "[hard case] %-22s N %3lld  sigma_yy/P %.4f +/- %.4f  phi %.4f  Z %.2f  max overlap/d %.3g "
      "(mean %.2g)  "
      "H %.3f..%.3f (measured %.3f..%.3f)  %lld steps  %.1f s\n",
      name.c_str(), static_cast<long long>(n), out.summary["pressure_ratio"],
      out.summary["pressure_ratio_err"], out.summary["packing_fraction"],
      out.summary["coordination"], out.max_overlap, out.mean_overlap, out.min_height,
      out.max_height, out.min_height_measured, out.max_height_measured,
      static_cast<long long>(out.summary["steps"]), out.wall_seconds);
  return out;
}

/// Mean sigma_yy over the measured window equals P within the t quantile of its block error
/// (student_t_998), and that error is small enough for the check to mean something.
inline void expect_pressure_servoed(const HardCaseResult& r, double measure_strain,
                                    double max_error, const std::string& name) {
  if (!r.ran) return;
  const double ratio = r.summary.at("pressure_ratio"), err = r.summary.at("pressure_ratio_err");
  const double t = student_t_998(static_cast<int>(measure_block_count(measure_strain)) - 1);
  EXPECT_LE(std::fabs(ratio - 1.0), t * err) << name << ": mean sigma_yy / P = " << ratio << " +/- "
                                             << err << " (tolerance " << t << " err)";
  EXPECT_GT(err, 0.0) << name;
  EXPECT_LT(err, max_error) << name << ": the measured window is too short to test the servo";
}

// ---- An elastic frictionless gas ----------------------------------------------------------------

struct EnergyParts {
  double kinetic = 0, elastic = 0;
  int contacts = 0;
  double total() const { return kinetic + elastic; }
};

struct EnergyTrace {
  double initial = 0;
  double max_relative_error = 0;   ///< max over the samples of |E - E0| / E0
  double mean_relative_error = 0;  ///< mean over the samples of |E - E0| / E0
  double relative_drift = 0;       ///< (mean E of the last tenth - of the first tenth) / E0
  std::vector<double> energy;      ///< E at each sample
};

/// n grains (p = 0.2) compressed to `packing` in a square cell, then given random velocities
/// (RMS 0.5 d / t_i per component, no net momentum) with restitution 1 (no dashpot), no friction,
/// no shear, a fixed cell, and a step of `timestep_fraction` of the shortest contact duration. The
/// physical state at t = 0 (positions, full-step velocities) depends on the seed only, not on the
/// step: the leapfrog's v(-1/2) is set from v(0) and the forces at t = 0.
struct ElasticGas {
  Simulation sim;

  ElasticGas(std::int64_t n, double packing, double timestep_fraction, std::uint64_t seed) {
    dense_packing(sim, n, 1.0, packing, false, seed, 0.0);
    SimulationParameters p = sim.parameters();
    p.law = make_contact_parameters(1000.0, 1.0, 0.0, 0.5);
    p.friction = false;
    const double m_min =
        std::numbers::pi * 0.8 * 0.8 / 4.0;  // the smallest grain allowed (d = 0.8)
    p.dt = timestep_fraction * contact_durations(0.5 * m_min, 1000.0, 0.0).half_period;
    p.sample_interval = 1000000;  // no stress samples needed
    sim.control = CellControl::Fixed;
    sim.box.shear_rate = 0.0;
    sim.velocity_decay_time = 0.0;
    Grains& g = sim.grains;
    std::mt19937_64 rng(seed + 1000);
    std::normal_distribution<double> normal(0.0, 0.5);
    double px = 0, py = 0, mass = 0;
    for (std::size_t k = 0; k < g.size(); ++k) {
      g.vx[k] = normal(rng);
      g.vy[k] = normal(rng);
      px += g.mass[k] * g.vx[k];
      py += g.mass[k] * g.vy[k];
      mass += g.mass[k];
    }
    for (std::size_t k = 0; k < g.size(); ++k) {
      g.vx[k] -= px / mass;
      g.vy[k] -= py / mass;
    }
    sim.set_parameters(p);
    sim.prime();  // list with damping 0, forces F(0)
    // v(-1/2) = v(0) - dt/2 a(0), so that v(0) is the drawn velocity whatever the step.
    AlignedVector<double> vx, vy, omega;
    sim.full_step_velocities(vx, vy, omega);
    for (std::size_t k = 0; k < g.size(); ++k) {
      g.vx[k] -= vx[k] - g.vx[k];
      g.vy[k] -= vy[k] - g.vy[k];
    }
    // The forces F(0) stand: without dashpot or friction they depend on the positions alone.
  }

  /// Kinetic energy of the full-step velocities v(n) plus k_n delta^2 / 2 over the touching pairs
  /// (every touching pair is in the list; the list holds each pair once).
  EnergyParts energy() const {
    EnergyParts e;
    AlignedVector<double> vx, vy, omega;
    sim.full_step_velocities(vx, vy, omega);
    const Grains& g = sim.grains;
    for (std::size_t k = 0; k < g.size(); ++k)
      e.kinetic += 0.5 * g.mass[k] * (vx[k] * vx[k] + vy[k] * vy[k]);
    const double kn = sim.parameters().law.normal_stiffness;
    for (std::size_t p = 0; p < sim.list.pairs(); ++p) {
      const std::int32_t i = sim.list.pair_i[p], j = sim.list.pair_j[p];
      const PairSeparation s = separation(sim.box, g.x[i], g.y[i], g.x[j], g.y[j]);
      const double overlap = g.radius[i] + g.radius[j] - std::hypot(s.dx, s.dy);
      if (overlap <= 0) continue;
      e.elastic += 0.5 * kn * overlap * overlap;
      ++e.contacts;
    }
    return e;
  }

  /// Advances `steps` steps, sampling the energy every `every` steps (and at the start).
  EnergyTrace run(std::int64_t steps, std::int64_t every) {
    EnergyTrace t;
    t.initial = energy().total();
    t.energy.push_back(t.initial);
    for (std::int64_t s = 1; s <= steps; ++s) {
      sim.advance();
      if (s % every == 0 || s == steps) t.energy.push_back(energy().total());
    }
    double sum = 0;
    for (const double e : t.energy) {
      const double r = std::fabs(e - t.initial) / t.initial;
      t.max_relative_error = std::max(t.max_relative_error, r);
      sum += r;
    }
    t.mean_relative_error = sum / static_cast<double>(t.energy.size());
    const std::size_t tenth = std::max<std::size_t>(1, t.energy.size() / 10);
    double first = 0, last = 0;
    for (std::size_t k = 0; k < tenth; ++k) {
      first += t.energy[k];
      last += t.energy[t.energy.size() - 1 - k];
    }
    t.relative_drift = (last - first) / static_cast<double>(tenth) / t.initial;
    return t;
  }
};

/// The engine-level tests of the files that include this header run on one thread (their
/// command-line cases pass --threads 1): on a shared machine a second thread costs more than it
/// saves on a few dozen grains. Registered once per test program.
class OneThreadEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { omp_set_num_threads(1); }
};
inline ::testing::Environment* const kOneThreadEnvironment =
    ::testing::AddGlobalTestEnvironment(new OneThreadEnvironment);

}  // namespace shearcell::testing
