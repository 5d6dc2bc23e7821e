#include "src/engine/scene.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "src/core/errors.h"
#include "src/engine/contact_model.h"
#include "src/engine/scene_builder.h"

namespace shearcell {

Scene resolve_scene(const SceneConfig& config) {
  Scene s;
  s.config = config;
  const GrainsConfig& g = config.grains;
  s.units.length = g.diameter;
  s.units.stress = config.flow.pressure;
  s.units.time = g.diameter * std::sqrt(g.density / config.flow.pressure);

  const double p = g.polydispersity;
  const double mean_area = std::numbers::pi / 4.0 * (1.0 + p * p / 3.0);  // pi/4 <d^2>
  const bool pressure = config.flow.pressure_control;
  if (pressure) {
    s.height = config.cell.height;
    s.length = config.cell.aspect * config.cell.height;
    s.grain_count = g.count ? *g.count
                            : std::max<std::int64_t>(2, std::llround(0.8 * s.length * s.height / mean_area));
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
      s.grain_count = std::max<std::int64_t>(2, std::llround(phi * s.length * s.height / mean_area));
    }
    s.shear_rate = *config.flow.shear_rate * s.units.time;
  }

  SimulationParameters& sp = s.simulation;
  const ContactConfig& c = config.contact;
  sp.law = make_contact_parameters(c.stiffness, c.restitution, c.friction, c.tangential_stiffness);
  sp.friction = c.friction > 0;
  sp.precision = config.run.precision == "mixed" ? Precision::Mixed : Precision::Double;
  const double d_min = 1.0 - p;
  const double m_min = std::numbers::pi * d_min * d_min / 4.0;
  s.shortest_contact = contact_durations(0.5 * m_min, c.stiffness, sp.law.damping_ratio).half_period;
  sp.dt = config.run.timestep * s.shortest_contact;
  sp.skin = config.neighbor.skin;
  sp.sort_interval = config.neighbor.sort_interval;
  // Ten stress samples per contact duration feed the servo filter.
  sp.sample_interval = std::max<std::int64_t>(1, std::llround(0.1 / config.run.timestep));
  sp.servo_gain = config.flow.servo_gain;
  sp.servo_filter_time = config.flow.servo_filter * s.shortest_contact;
  sp.target_packing = pressure ? 0.8 : *config.flow.packing_fraction;
  s.observable_steps = std::max<std::int64_t>(
      sp.sample_interval,
      sp.sample_interval * std::llround(config.output.observable_interval / config.run.timestep /
                                        static_cast<double>(sp.sample_interval)));
  s.msd_steps = std::max<std::int64_t>(1, std::llround(1.0 / config.run.timestep));

  // The neighbour stencil needs 4 x 3 cells of one list radius; the servo may shrink H a little.
  const double list_radius = 2.0 * (0.5 * (1.0 + p)) + sp.skin;
  const double shrink_margin = 0.9;
  if (s.length * shrink_margin < 4.0 * list_radius || s.height * shrink_margin < 3.0 * list_radius) {
    std::ostringstream m;
    m << "cell.height = " << config.cell.height << " (with cell.aspect = " << config.cell.aspect
      << ") is too small: the cell must be at least " << 3.0 * list_radius / shrink_margin
      << " d high and " << 4.0 * list_radius / shrink_margin
      << " d long (3 and 4 neighbour-list radii of largest diameter + neighbor.skin)";
    throw InputError(m.str());
  }
  return s;
}

}  // namespace shearcell
