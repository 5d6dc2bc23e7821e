#pragma once
// The scene, as the user wrote it (user units), after validation and defaults. INTERFACE.md lists
// the keys; config_loader.h turns TOML (and --set overrides) into this and back.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace shearcell {

struct GrainsConfig {
  double diameter = 1.0;        ///< mean diameter d (user length unit)
  double polydispersity = 0.2;  ///< diameters uniform in d (1 +/- p)
  double density = 1.0;         ///< 2D density rho (mass per area)
  std::optional<std::int64_t>
      count;  ///< number of grains; absent: from the cell size at ~0.8 packing
};

struct ContactConfig {
  double stiffness = 1000.0;  ///< k_n / P
  double restitution = 0.5;   ///< normal restitution e, same for every pair of sizes
  double friction = 0.5;      ///< Coulomb coefficient; 0 drops tangential springs and rotation
  double tangential_stiffness = 0.5;  ///< k_t / k_n
};

struct CellConfig {
  double height = 20.0;  ///< target H in mean diameters
  double aspect = 1.0;   ///< L / H
};

struct FlowConfig {
  double inertial_number = 0.1;            ///< I; gamma_dot = I / t_i (pressure-controlled scenes)
  double pressure = 1.0;                   ///< imposed normal stress P (user stress unit)
  bool pressure_control = true;            ///< false: constant volume
  std::optional<double> packing_fraction;  ///< constant-volume scenes: target packing
  std::optional<double> shear_rate;        ///< constant-volume scenes: gamma_dot (user time unit)
  /// k_p t_i in dH/dt / H = k_p (sigma_yy - P) / P at stiffness 1000; the engine scales it by
  /// 1000 / stiffness so the servo relaxes in the same time (about 0.2 t_i) at any stiffness.
  double servo_gain = 1e-2;
  double servo_filter = 5.0;  ///< sigma_yy filter time, in shortest contact durations
};

struct RunConfig {
  /// Strain sheared before measuring; nullopt means "auto" (steady-state detection).
  std::optional<double> steady_strain;
  double steady_strain_max = 20.0;  ///< cap on the "auto" detection
  double measure_strain = 25.0;
  double timestep = 0.02;  ///< dt as a fraction of the shortest contact duration
  std::int64_t seed = 1;
  std::int64_t threads = 0;  ///< 0: every core, at most one per 1,500 grains
  std::string precision =
      "double";  ///< "double" or "mixed" (double positions, float force arithmetic)
};

struct NeighborConfig {
  double skin = 0.3;                ///< Verlet skin, in d
  std::int64_t sort_interval = 10;  ///< neighbour rebuilds between re-sorts along the cell curve
};

struct OutputConfig {
  std::optional<double> frame_interval;  ///< strain between saved frames; absent or 0: none
  double checkpoint_minutes = 10.0;
  double observable_interval = 10.0;  ///< contact durations between observable rows
};

struct AnalysisConfig {
  bool msd = true;
  bool vortices = true;
  std::int64_t snapshots = 100;
  double fit_from = 2.0;   ///< fit MSD = 2 D t for t gamma_dot above this
  double bin_width = 0.1;  ///< g(r) bin width, in d
  bool self_pairs = true;  ///< g(r) counts a grain with itself (r = 0) when it is in a vortex
  // Readings of the paper's vortex size that it leaves open (docs/reproduction.md compares them).
  std::string jamming_threshold = "all_edges";  ///< "all_edges" or "touching"
  std::string pair_weight = "probability";      ///< "probability" or "count"
  std::string pair_distance = "centres";        ///< "centres" or "contact"
  /// g(r): all pairs closer than this (d) are counted (a cell list).
  double exact_pairs_within = 6.0;
  /// g(r): the near counts in every this many snapshots.
  std::int64_t near_pair_interval = 1;
  /// g(r): the all-pairs counts beyond exact_pairs_within: "homogeneous" or "counted".
  std::string far_pairs = "homogeneous";
  /// g(r), far_pairs = "counted": the pair distances its reference histogram may count.
  double reference_pairs = 5e7;
  bool tracking = false;         ///< vortex tracks (lifetime, rotation, random-walk steps)
  double track_interval = 0.05;  ///< strain between tracking frames
  double track_overlap = 0.5;    ///< fraction of a vortex's grains a frame-to-frame link needs
};

struct SceneConfig {
  GrainsConfig grains;
  ContactConfig contact;
  CellConfig cell;
  FlowConfig flow;
  RunConfig run;
  NeighborConfig neighbor;
  OutputConfig output;
  AnalysisConfig analysis;
};

}  // namespace shearcell
