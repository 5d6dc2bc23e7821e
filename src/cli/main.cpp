// shearcell: the command line of INTERFACE.md.
//   shearcell run CONFIG.toml [--out DIR] [--set SECTION.KEY=VALUE]... [--threads N] [--quiet]
//                 [--strict]
//   shearcell run --resume --out DIR [CONFIG.toml] [--set SECTION.KEY=VALUE]...
//   shearcell analyze DIR [--set analysis.KEY=VALUE]... [--summary FILE.json]
//   shearcell check CONFIG.toml [--set SECTION.KEY=VALUE]...
//   shearcell info FILE.h5
//   shearcell export DIR --format xyz|h5md3d [--frames FIRST:LAST:STEP] [--out FILE]
// Options go before or after the positional argument. Exit status: 0 success, 2 bad input (one
// message on stderr), 3 a finished run with warnings under --strict, 1 failure while running.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "src/config/config_loader.h"
#include "src/core/errors.h"
#include "src/engine/offline_analysis.h"
#include "src/engine/output_recorder.h"
#include "src/engine/run_context.h"
#include "src/engine/run_driver.h"
#include "src/engine/scene.h"
#include "src/io/checkpoint_file.h"
#include "src/io/h5md_writer.h"
#include "src/io/trajectory_export.h"

namespace {

/// Where a checkpointed run stands: its phase, step, time and strain, and the window's progress.
void print_checkpoint_progress(const shearcell::io::CheckpointData& data) {
  const auto integer = [&](const char* name) -> long long {
    const auto it = data.integers.find(name);
    return it == data.integers.end() || it->second.empty() ? -1 : it->second[0];
  };
  const auto real = [&](const char* name) {
    const auto it = data.reals.find(name);
    return it == data.reals.end() || it->second.empty() ? 0.0 : it->second[0];
  };
  const long long phase = integer("driver/phase");
  const double strain = real("sim/strain");
  const char* name = phase >= 0 && phase <= 3
                         ? shearcell::phase_name(static_cast<shearcell::Phase>(phase))
                         : "unknown";
  std::printf("  phase   %s\n", name);
  std::printf("  step    %lld (time %.6g t_i, strain %.6g since the shear started)\n",
              integer("sim/step"), real("sim/time"), strain);
  const auto config = data.texts.find("config");
  if (config == data.texts.end()) return;
  const shearcell::SceneConfig c = shearcell::parse_config(config->second, "checkpointed config");
  if (phase == static_cast<long long>(shearcell::Phase::Measure) ||
      phase == static_cast<long long>(shearcell::Phase::Done)) {
    const double start = real("driver/measure_start_strain");
    std::printf("  window  %.6g of %.6g strains measured (steady state at strain %.6g)\n",
                strain - start, c.run.measure_strain, start);
  }
}

/// `shearcell run`: its options, and the run they describe.
struct RunCommand {
  std::string config_path, out_dir;
  std::vector<std::string> overrides;
  int threads = 0;
  bool resume = false, quiet = false, strict = false;
  long long stop_after = -1;
  CLI::App* app = nullptr;

  void add_to(CLI::App& parent) {
    app = parent.add_subcommand("run", "run a scene");
    app->add_option("config", config_path,
                    "scene config (TOML); with --resume, default: the directory's config.toml");
    app->add_option("--out", out_dir, "output directory (default: out/<config name>)");
    app->add_option("--set", overrides, "override a config key: SECTION.KEY=VALUE (repeatable)")
        ->allow_extra_args(false);
    app->add_option("--threads", threads,
                    "threads (overrides run.threads; 0: every core, at most one per 1,500 grains)")
        ->check(CLI::Range(0, 1024));
    app->add_flag("--resume", resume, "continue the run checkpointed in the output directory");
    app->add_flag("--quiet", quiet, "no progress or result block on stderr (warnings still)");
    app->add_flag("--strict", strict, "exit with status 3 when the finished run has warnings");
    app->add_option("--stop-after-steps", stop_after,
                    "checkpoint and stop after this many steps (testing resume)")
        ->group("");
  }

  int execute() {
    if (config_path.empty()) {
      // A resumed run reads its own directory's config unless given one.
      if (!resume)
        throw shearcell::InputError(
            "run: a scene config is required (shearcell run CONFIG.toml), or --resume --out DIR "
            "to continue the run in DIR with its own config.toml");
      if (out_dir.empty())
        throw shearcell::InputError(
            "run --resume without a config: --out DIR is required (the run to continue)");
      shearcell::OutputRecorder::require_checkpoint(out_dir);  // before reading its config
      config_path = (std::filesystem::path(out_dir) / "config.toml").string();
      if (!std::filesystem::exists(config_path))
        throw shearcell::InputError("--resume --out " + out_dir + ": " + config_path +
                                    " does not exist (not a run directory)");
    }
    shearcell::SceneConfig config = shearcell::load_config(config_path, overrides);
    shearcell::RunOptions options;
    options.out_dir = out_dir.empty()
                          ? std::filesystem::path("out") / std::filesystem::path(config_path).stem()
                          : std::filesystem::path(out_dir);
    options.strict = strict;
    options.threads = threads;
    options.resume = resume;
    options.quiet = quiet;
    options.stop_after_steps = stop_after;
    shearcell::install_stop_handlers();
    return shearcell::run_scene(config, options);
  }
};

/// `shearcell analyze`.
struct AnalyzeCommand {
  std::string dir, summary;
  std::vector<std::string> overrides;
  bool quiet = false;
  CLI::App* app = nullptr;

  void add_to(CLI::App& parent) {
    app = parent.add_subcommand("analyze", "analyse the frames saved in a run directory");
    app->add_option("dir", dir, "run directory")->required();
    app->add_option("--set", overrides, "override an analysis key: analysis.KEY=VALUE")
        ->allow_extra_args(false);
    app->add_flag("--quiet", quiet, "no progress on stderr");
    app->add_option("--summary", summary,
                    "write the results to this JSON file only (default: DIR/analysis.json and "
                    "/analysis/offline in run.h5; the run's own summary.json and /analysis stay)");
  }

  int execute() const {
    for (const auto& o : overrides)
      if (o.rfind("analysis.", 0) != 0)
        throw shearcell::InputError("--set " + o + ": analyze takes only analysis.* keys");
    return shearcell::analyze_run(dir, overrides, quiet, summary);
  }
};

/// `shearcell check`: the scene's cost as one JSON line.
struct CheckCommand {
  std::string path;
  std::vector<std::string> overrides;
  CLI::App* app = nullptr;

  void add_to(CLI::App& parent) {
    app = parent.add_subcommand(
        "check",
        "validate a scene and print what a run of it costs (grains, steps) as one JSON line");
    app->add_option("config", path, "scene config (TOML)")->required();
    app->add_option("--set", overrides, "override a config key: SECTION.KEY=VALUE (repeatable)")
        ->allow_extra_args(false);
  }

  int execute() const {
    const shearcell::Scene scene =
        shearcell::resolve_scene(shearcell::load_config(path, overrides));
    const auto& run_config = scene.config.run;
    const double dt = scene.simulation.dt;
    // Steps per unit strain: the cost model of a sweep multiplies them by grains and strains.
    std::printf(
        "{\"grains\": %lld, \"friction\": %s, \"timestep\": %.17g, \"shear_rate\": %.17g, "
        "\"steps_per_strain\": %.17g, \"steady_strain\": %s, \"steady_strain_max\": %.17g, "
        "\"measure_strain\": %.17g}\n",
        static_cast<long long>(scene.grain_count), scene.simulation.friction ? "true" : "false", dt,
        scene.shear_rate, scene.shear_rate > 0 ? 1.0 / (dt * scene.shear_rate) : 0.0,
        run_config.steady_strain ? std::to_string(*run_config.steady_strain).c_str() : "null",
        run_config.steady_strain_max, run_config.measure_strain);
    return 0;
  }
};

/// `shearcell info`: a checkpoint's progress and arrays, or a run file's contents.
struct InfoCommand {
  std::string path;
  CLI::App* app = nullptr;

  void add_to(CLI::App& parent) {
    app = parent.add_subcommand("info", "what a run or checkpoint file holds");
    app->add_option("file", path, "run.h5 or checkpoint.h5")->required();
  }

  int execute() const {
    if (!std::filesystem::exists(path)) throw shearcell::InputError(path + ": no such file");
    if (shearcell::io::is_checkpoint_file(path)) {
      const auto data = shearcell::io::read_checkpoint(path);
      std::printf("%s: shearcell checkpoint (format %lld), verified checksum\n", path.c_str(),
                  static_cast<long long>(shearcell::io::kCheckpointFormatVersion));
      print_checkpoint_progress(data);
      std::printf("arrays:\n");
      for (const auto& [name, v] : data.reals)
        std::printf("  real    %-40s %zu\n", name.c_str(), v.size());
      for (const auto& [name, v] : data.integers)
        std::printf("  integer %-40s %zu\n", name.c_str(), v.size());
      for (const auto& [name, v] : data.texts)
        std::printf("  text    %-40s %zu bytes\n", name.c_str(), v.size());
      return 0;
    }
    const shearcell::io::H5mdReader reader(path);
    std::printf("%s", reader.describe().c_str());
    return 0;
  }
};

/// `shearcell export`.
struct ExportCommand {
  shearcell::io::TrajectoryExportRequest request;
  std::string dir, out;
  CLI::App* app = nullptr;

  void add_to(CLI::App& parent) {
    app = parent.add_subcommand("export",
                                "the saved frames as extended XYZ (OVITO) or 3D H5MD (MDAnalysis)");
    app->add_option("dir", dir, "run directory")->required();
    app->add_option("--format", request.format, "xyz or h5md3d")->required();
    app->add_option("--frames", request.frames,
                    "FIRST:LAST:STEP among the saved frames, LAST excluded (default: all)");
    app->add_option("--out", out,
                    "file to write (default: DIR/trajectory.xyz or DIR/trajectory.h5md)");
  }

  int execute() {
    request.run_dir = dir;
    request.out = out;
    const auto result = shearcell::io::export_trajectory(request);
    std::printf("%s: %lld frames (%s)\n", result.out.c_str(), static_cast<long long>(result.frames),
                request.format.c_str());
    return 0;
  }
};

int run_main(int argc, char** argv) {
  CLI::App app{"shearcell: plane shear of polydisperse disks in a Lees-Edwards cell"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("shearcell ") + SHEARCELL_VERSION + " (" +
                                        SHEARCELL_SIMD_LEVEL + ")");
  RunCommand run;
  AnalyzeCommand analyze;
  CheckCommand check;
  InfoCommand info;
  ExportCommand export_command;
  run.add_to(app);
  analyze.add_to(app);
  check.add_to(app);
  info.add_to(app);
  export_command.add_to(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "shearcell: %s (see shearcell --help)\n", e.what());
    return 2;
  }
  if (*run.app) return run.execute();
  if (*analyze.app) return analyze.execute();
  if (*check.app) return check.execute();
  if (*info.app) return info.execute();
  if (*export_command.app) return export_command.execute();
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const shearcell::InputError& e) {
    std::fprintf(stderr, "shearcell: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shearcell: error: %s\n", e.what());
    return 1;
  }
}
