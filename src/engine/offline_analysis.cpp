#include "src/engine/offline_analysis.h"

#include <cmath>
#include <cstdio>
#include <optional>

#include "src/config/config_loader.h"
#include "src/core/errors.h"
#include "src/engine/online_analysis.h"
#include "src/engine/scene.h"
#include "src/engine/snapshot_schedule.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {

int analyze_run(const std::filesystem::path& dir, const std::vector<std::string>& overrides,
                bool quiet, const std::filesystem::path& summary_path) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw InputError("analyze " + dir.string() + ": not a directory");
  if (!fs::exists(dir / "config.toml") || !fs::exists(dir / "run.h5"))
    throw InputError("analyze " + dir.string() +
                     ": not a run directory (it needs config.toml and run.h5)");
  const Scene scene = resolve_scene(load_config(dir / "config.toml", overrides));
  const SceneConfig& c = scene.config;
  const UserUnits& u = scene.units;
  std::int64_t frames = 0;
  std::optional<MsdResult> msd;
  std::unique_ptr<VortexAnalysis> vortices;
  {
    const io::H5mdReader reader(dir / "run.h5");
    frames = reader.frame_count();
    if (frames == 0)
      throw InputError("analyze " + dir.string() +
                       ": run.h5 holds no frames (output.frame_interval was absent or 0)");
    if (!c.output.frame_interval || *c.output.frame_interval <= 0)
      throw InputError("analyze " + dir.string() + ": config.toml has no output.frame_interval");
    const double interval = *c.output.frame_interval;
    auto box_of = [&](const io::H5mdFrame& f) {
      return LeesEdwardsBox{f.edges[0][0] / u.length, f.edges[1][1] / u.length,
                            f.edges[1][0] / u.length, scene.shear_rate};
    };
    const auto scaled = [](std::vector<double> v, double factor) {
      for (double& x : v) x /= factor;
      return v;
    };
    if (c.analysis.vortices) {
      // The run chose its snapshots among these frames with the same rule and seed.
      const auto chosen =
          choose_snapshots(frames, c.analysis.snapshots, static_cast<std::uint64_t>(c.run.seed));
      for (std::size_t k = 0; k < chosen.size(); ++k) {
        const io::H5mdFrame f = reader.read_frame(chosen[k]);
        const LeesEdwardsBox box = box_of(f);
        if (!vortices) {
          std::vector<double> radius = reader.diameters();
          for (double& r : radius) r = 0.5 * r / u.length;
          vortices = std::make_unique<VortexAnalysis>(c, box_of(reader.read_frame(0)), radius);
        }
        vortices->add(scaled(f.x, u.length), scaled(f.y, u.length), scaled(f.vx, u.velocity()),
                      scaled(f.vy, u.velocity()), box, f.step, chosen[k]);
        if (!quiet)
          std::fprintf(stderr, "[analyze] vortices: snapshot %zu / %zu\r", k + 1, chosen.size());
      }
      if (!quiet) std::fprintf(stderr, "\n");
    }
    if (c.analysis.msd) {
      if (!reader.has_observable("frame_displacement_y"))
        throw InputError("analyze " + dir.string() +
                         ": run.h5 lacks observables/frame_displacement_y");
      const io::H5mdObservable dy = reader.read_observable("frame_displacement_y");
      const std::size_t n = static_cast<std::size_t>(reader.grain_count());
      const std::size_t samples = dy.value.size() / n;
      MsdOptions o;
      o.sample_interval = interval / scene.shear_rate;
      o.window_length = c.run.measure_strain / scene.shear_rate;
      o.shear_rate = scene.shear_rate;
      o.fit_from = c.analysis.fit_from;
      MsdAccumulator acc(n, o);
      std::vector<double> row(n);
      for (std::size_t k = 0; k < samples; ++k) {
        for (std::size_t g = 0; g < n; ++g) row[g] = dy.value[k * n + g] / u.length;
        acc.add_sample(static_cast<double>(k) * o.sample_interval, row);
      }
      msd = acc.result();
    }
  }
  // What this call recomputed from the frames, and with which settings: the run's own results
  // (summary.json, /analysis) stay as the run wrote them.
  const std::string source =
      std::string("frames (shearcell analyze): ") + (msd && vortices ? "MSD and vortices"
                                                     : msd           ? "MSD"
                                                                     : "vortices");
  io::SummaryJson summary;
  summary.set("analysis_source", source);
  summary.set("analysis_frames", frames);
  summary.set("analysis_frame_interval", *c.output.frame_interval);
  summary.set("analysis_snapshots_asked", c.analysis.snapshots);
  summary.set("analysis_bin_width", c.analysis.bin_width);
  summary.set("analysis_fit_from", c.analysis.fit_from);
  const fs::path json_path = summary_path.empty() ? dir / "analysis.json" : summary_path;
  if (summary_path.empty()) {
    io::H5mdWriter writer = io::H5mdWriter::open_for_append(dir / "run.h5", scene.grain_count);
    writer.set_analysis_group("analysis/offline");
    report_analysis(msd, vortices.get(), scene.shear_rate, u, summary, &writer);
    writer.close();
  } else {
    report_analysis(msd, vortices.get(), scene.shear_rate, u, summary, nullptr);
  }
  summary.write_atomically(json_path);
  if (!quiet) std::fprintf(stderr, "[analyze] wrote %s\n", json_path.string().c_str());
  return 0;
}

}  // namespace shearcell
