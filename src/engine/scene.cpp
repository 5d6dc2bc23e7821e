#include "src/engine/scene.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "src/core/errors.h"
#include "src/engine/contact_model.h"
#include "src/engine/scene_builder.h"

namespace shearcell {

namespace {

/// pi / 4 <d^2>: the mean grain area, in d^2.
double mean_grain_area(const GrainsConfig& g) {
  const double p = g.polydispersity;
  return std::numbers::pi / 4.0 * (1.0 + p * p / 3.0);
}

/// The cell and the grain count: from the count when given, else from cell.height; the shear
/// rate in engine units.
void resolve_cell(const SceneConfig& config, Scene& s) {
  const GrainsConfig& g = config.grains;
  const double mean_area = mean_grain_area(g);
  const bool pressure = config.flow.pressure_control;
  if (pressure) {
    if (g.count) {
      // The preparation compresses the grains to P, near packing 0.8, in a cell of the configured
      // shape: with the count given, it (not cell.height) sets the size of that cell.
      s.grain_count = *g.count;
      s.height =
          std::sqrt(static_cast<double>(s.grain_count) * mean_area / 0.8 / config.cell.aspect);
      s.length = config.cell.aspect * s.height;
    } else {
      s.height = config.cell.height;
      s.length = config.cell.aspect * config.cell.height;
      s.grain_count =
          std::max<std::int64_t>(2, std::llround(0.8 * s.length * s.height / mean_area));
    }
    s.shear_rate = config.flow.inertial_number;
  } else {
    const double phi = *config.flow.packing_fraction;
    if (g.count) {
      s.grain_count = *g.count;
      const double area = static_cast<double>(s.grain_count) * mean_area / phi;
      s.height = std::sqrt(area / config.cell.aspect);
      s.length = config.cell.aspect * s.height;
    } else {
      s.height = config.cell.height;
      s.length = config.cell.aspect * config.cell.height;
      s.grain_count =
          std::max<std::int64_t>(2, std::llround(phi * s.length * s.height / mean_area));
    }
    s.shear_rate = *config.flow.shear_rate * s.units.time;
    // The run ends after shearing run.steady_strain and run.measure_strain: without shear, never.
    if (!(s.shear_rate > 0)) {
      std::ostringstream m;
      m << "flow.shear_rate = " << *config.flow.shear_rate
        << " never accumulates the strain that run.steady_strain and run.measure_strain count, so "
           "the run would not end: allowed gamma_dot > 0";
      throw InputError(m.str());
    }
  }
}

/// The engine's parameters: contact law, time step, list, servo, sampling.
void resolve_simulation(const SceneConfig& config, Scene& s) {
  const double p = config.grains.polydispersity;
  const bool pressure = config.flow.pressure_control;
  SimulationParameters& sp = s.simulation;
  const ContactConfig& c = config.contact;
  // Elastic frictionless grains dissipate nothing: shear heats them without bound, there is no
  // steady state, and under pressure control the cell grows for ever.
  if (c.restitution >= 1.0 && c.friction == 0.0) {
    throw InputError(
        "contact.restitution = 1 with contact.friction = 0 dissipates no energy: the shear heats "
        "the grains without bound and the flow has no steady state (under pressure control the "
        "cell grows for ever); allowed: contact.restitution < 1 or contact.friction > 0");
  }
  sp.law = make_contact_parameters(c.stiffness, c.restitution, c.friction, c.tangential_stiffness);
  sp.friction = c.friction > 0;
  sp.precision = config.run.precision == "mixed" ? Precision::Mixed : Precision::Double;
  const double d_min = 1.0 - p;
  const double m_min = std::numbers::pi * d_min * d_min / 4.0;
  s.shortest_contact =
      contact_durations(0.5 * m_min, c.stiffness, sp.law.damping_ratio).half_period;
  sp.dt = config.run.timestep * s.shortest_contact;
  sp.skin = config.neighbor.skin;
  sp.sort_interval = config.neighbor.sort_interval;
  // Only the MSD, the vortex tracks (the grains' steps) and the saved frames read each grain's own
  // y motion: a run with none of them (a speed benchmark, a rheology run) does not pay for it.
  sp.track_displacement_y = config.analysis.msd || config.analysis.tracking ||
                            (config.output.frame_interval && *config.output.frame_interval > 0);
  // Nothing the run driver writes or measures reads a single pair's force.
  sp.store_pair_forces = false;
  // Ten stress samples per contact duration feed the servo filter.
  sp.sample_interval = std::max<std::int64_t>(1, std::llround(0.1 / config.run.timestep));
  // The packing resists a strain with a stress of order k_n / 2: scaling the gain by 1000 / k_n
  // keeps the servo's relaxation time, 1 / (k_p k_n / 2), at any stiffness (0.2 t_i at the
  // defaults), well above the contact duration, so the explicit update stays stable.
  sp.servo_gain = config.flow.servo_gain * 1000.0 / c.stiffness;
  sp.servo_filter_time = config.flow.servo_filter * s.shortest_contact;
  sp.target_packing = pressure ? 0.8 : *config.flow.packing_fraction;
  s.observable_steps = std::max<std::int64_t>(
      sp.sample_interval,
      sp.sample_interval * std::llround(config.output.observable_interval / config.run.timestep /
                                        static_cast<double>(sp.sample_interval)));
  s.msd_steps = std::max<std::int64_t>(1, std::llround(1.0 / config.run.timestep));
}

/// Refuses a cell too small for the neighbour stencil, naming the key that set its size.
void check_cell_size(const SceneConfig& config, const Scene& s) {
  const GrainsConfig& g = config.grains;
  const double p = g.polydispersity;
  const double mean_area = mean_grain_area(g);
  const bool pressure = config.flow.pressure_control;
  const SimulationParameters& sp = s.simulation;
  const ContactConfig& c = config.contact;
  // The neighbour stencil needs 4 x 3 cells of one list radius. Under pressure control the cell
  // is not the target: soft contacts let P compress the grains past the packing 0.8 the grain count
  // assumes (measured: about 0.78 + 2 P / k_n during the isotropic preparation, so 0.98 at
  // k_n = 10 P), and the servo may shrink H a little more. The margin on each side assumes the
  // packing reaches 0.84 + 3 P / k_n, and at least 10 %.
  const double list_radius = 2.0 * (0.5 * (1.0 + p)) + sp.skin;
  const double densest = 0.84 + 3.0 / c.stiffness;
  const double shrink_margin = pressure ? std::min(0.9, std::sqrt(0.8 / densest)) : 0.9;
  const double min_height =
      std::max(3.0 * list_radius, 4.0 * list_radius / config.cell.aspect) / shrink_margin;
  if (s.height < min_height) {
    std::ostringstream m;
    const char* soft = shrink_margin < 0.9
                           ? ", with room for the soft contacts of contact.stiffness to "
                             "compress the packing"
                           : "";
    if (g.count) {
      // The count sets the size of the cell.
      const double min_count = (pressure ? 0.8 : *config.flow.packing_fraction) *
                               config.cell.aspect * min_height * min_height / mean_area;
      m << "grains.count = " << *g.count << " (with cell.aspect = " << config.cell.aspect
        << ") makes a cell of " << s.height << " d x " << s.length
        << " d, too small for the neighbour stencil: allowed N >= " << std::ceil(min_count)
        << " (a cell at least " << min_height << " d high and " << config.cell.aspect * min_height
        << " d long: 3 and 4 neighbour-list radii of largest diameter + neighbor.skin" << soft
        << ")";
    } else {
      m << "cell.height = " << config.cell.height << " (with cell.aspect = " << config.cell.aspect
        << ") is too small: the cell must be at least " << min_height << " d high and "
        << config.cell.aspect * min_height
        << " d long (3 and 4 neighbour-list radii of largest diameter + neighbor.skin" << soft
        << ")";
    }
    throw InputError(m.str());
  }
}

}  // namespace

Scene resolve_scene(const SceneConfig& config) {
  Scene s;
  s.config = config;
  const GrainsConfig& g = config.grains;
  s.units.length = g.diameter;
  s.units.stress = config.flow.pressure;
  s.units.time = g.diameter * std::sqrt(g.density / config.flow.pressure);
  resolve_cell(config, s);
  resolve_simulation(config, s);
  check_cell_size(config, s);
  // Counted far bins come with near bins counted in every snapshot (pair_correlation.h).
  if (config.analysis.far_pairs == "counted" && config.analysis.near_pair_interval != 1)
    throw InputError(
        "analysis.near_pair_interval = " + std::to_string(config.analysis.near_pair_interval) +
        " applies to analysis.far_pairs = \"homogeneous\" only: allowed 1 with "
        "analysis.far_pairs = \"counted\"");
  return s;
}

}  // namespace shearcell
