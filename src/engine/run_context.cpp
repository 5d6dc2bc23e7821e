#include "src/engine/run_context.h"

#include <omp.h>

#include "src/core/errors.h"

namespace shearcell {

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::Prepare:
      return "prepare";
    case Phase::Steady:
      return "steady";
    case Phase::Measure:
      return "measure";
    case Phase::Done:
      return "done";
  }
  return "?";
}

RunContext::RunContext(const SceneConfig& config, const RunOptions& run_options)
    : scene(resolve_scene(config)),
      options(run_options),
      window_layout_strain(scene.config.run.measure_strain),
      window_loaded_strain(scene.config.run.measure_strain) {
  int n = options.threads > 0 ? options.threads : static_cast<int>(scene.config.run.threads);
  // Automatic: capped by OpenMP's own count, which is the cores' unless OMP_NUM_THREADS says less.
  if (n == 0) n = automatic_thread_count(scene.grain_count, omp_get_max_threads());
  omp_set_num_threads(n);
  threads = omp_get_max_threads();
}

void RunContext::prepare_load() {
  sim.sync_velocity_estimates();  // the loaded arrays, not an earlier grain view, are the state
  sim.grains.resize(static_cast<std::size_t>(scene.grain_count), scene.simulation.friction);
  sim.set_parameters(scene.simulation);  // the analyses read the step while loading
}

void RunContext::check_loaded(const std::string& file) {
  if (sim.grains.size() != static_cast<std::size_t>(scene.grain_count))
    throw InputError(file + ": the checkpoint holds " + std::to_string(sim.grains.size()) +
                     " grains, the config " + std::to_string(scene.grain_count));
  sim.set_parameters(scene.simulation);  // again: the grain area comes from the loaded radii
  sim.list.index_pairs(sim.grains);
  if (!sim.list.force_sums_fit(sim.grains.size()))
    throw InputError(file +
                     ": corrupted checkpoint (its force sums do not match its neighbour list)");
}

}  // namespace shearcell
