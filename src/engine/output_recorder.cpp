#include "src/engine/output_recorder.h"

#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>

#include "src/core/errors.h"
#include "src/engine/run_file_units.h"
#include "src/engine/snapshot_schedule.h"
#include "src/io/atomic_file.h"

namespace shearcell {

OutputRecorder::OutputRecorder(const RunContext& run)
    : path_(run.options.out_dir / "run.h5"),
      grain_count_(run.scene.grain_count),
      units_(run.scene.units),
      row_trigger_(Trigger::after_steps(run.scene.observable_steps)) {
  const SceneConfig& c = run.scene.config;
  // The frame strains are snapshot_schedule.h's, so snapshots chosen among frames coincide with
  // them.
  if (c.output.frame_interval && *c.output.frame_interval > 0)
    frame_offsets_ = frame_strains(c.run.measure_strain, *c.output.frame_interval);
}

void OutputRecorder::require_checkpoint(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  if (fs::exists(dir / "checkpoint.h5")) return;
  throw InputError("--resume: " + (dir / "checkpoint.h5").string() + " does not exist" +
                   (fs::exists(dir / "run.h5")
                        ? " (the run stopped before its first checkpoint): run it again without "
                          "--resume, which starts it afresh in this directory"
                        : " (not a run directory)"));
}

void OutputRecorder::check_directory(const RunOptions& options) {
  namespace fs = std::filesystem;
  const fs::path dir = options.out_dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("--out " + dir.string() + ": cannot create the output directory (" +
                     ec.message() + ")");
  const fs::path probe = dir / ".shearcell-write-test";
  {
    std::ofstream f(probe);
    f << "probe";
    if (!f) throw InputError("--out " + dir.string() + ": the output directory is not writable");
  }
  fs::remove(probe, ec);
  const bool has_checkpoint = fs::exists(dir / "checkpoint.h5");
  const bool finished = fs::exists(dir / "summary.json");
  if (!options.resume && (has_checkpoint || finished))
    throw InputError("--out " + dir.string() + " already holds a run (" +
                     (has_checkpoint ? "checkpoint.h5" : "summary.json") +
                     "): pass --resume to continue it, or choose another --out");
  if (options.resume) require_checkpoint(dir);
  // A run stopped before its first checkpoint (killed, or a crash) cannot be continued: a fresh
  // run takes the directory over, replacing its run.h5 and config.toml.
  if (!options.resume && fs::exists(dir / "run.h5") && !options.quiet)
    std::fprintf(stderr,
                 "note: %s holds a run.h5 without checkpoint or summary (a run stopped before "
                 "its first checkpoint): starting afresh there\n",
                 dir.string().c_str());
}

void OutputRecorder::create_files(const RunContext& run, const std::string& config_text) {
  const auto config_path = run.options.out_dir / "config.toml";
  {
    std::ofstream f(config_path);
    f << config_text;
    if (!f) throw RunError("cannot write " + config_path.string());
  }
  const Grains& g = run.sim.grains;
  std::vector<double> diameters;
  gather_in_id_order(g, g.radius, diameters, [&](double r) { return 2.0 * r * units_.length; });
  io::H5mdWriter writer = io::H5mdWriter::create(path_, grain_count_, diameters, SHEARCELL_VERSION,
                                                 run_file_units(units_));
  writer.declare_observable("stress", {2, 2});
  written_rows_ = writer.row_counts();
  writer.close();
}

void OutputRecorder::on_sample(const Sample& s, Phase phase) {
  row_.add(s);
  if (row_trigger_({s.step, s.strain, 0})) write_row(s, phase);
}

void OutputRecorder::write_row(const Sample& last, Phase phase) {
  const double n = row_.count;
  const UserUnits& u = units_;
  const double t = last.time * u.time;
  auto row = [&](const char* name, std::vector<double> value) {
    pending_.rows.push_back({name, last.step, t, std::move(value)});
  };
  row("strain", {last.strain});
  row("phase", {static_cast<double>(phase)});
  row("cell_height", {row_.height / n * u.length});
  row("offset", {last.offset * u.length});
  row("stress", {row_.stress_xx / n * u.stress, row_.stress_xy / n * u.stress,
                 row_.stress_yx / n * u.stress, row_.stress_yy / n * u.stress});
  row("packing_fraction", {row_.packing / n});
  row("coordination", {row_.coordination / n});
  // Per grain, in the user's energy unit P d^2 (per unit thickness).
  row("kinetic_energy", {row_.kinetic / n * u.stress * u.length * u.length});
  row_ = {};
}

Trigger OutputRecorder::frame_trigger(double measure_start_strain) const {
  if (frames_written_ >= static_cast<std::int64_t>(frame_offsets_.size()))
    return Trigger::at_strain(std::numeric_limits<double>::infinity());
  return Trigger::at_strain(measure_start_strain +
                            frame_offsets_[static_cast<std::size_t>(frames_written_)]);
}

void OutputRecorder::after_step(const RunContext& run, double measure_start_strain) {
  if (frame_trigger(measure_start_strain).due({run.sim.step, run.sim.strain, 0}))
    write_frame(run.sim);
}

void OutputRecorder::write_frame(const Simulation& sim) {
  const Grains& g = sim.grains;
  AlignedVector<double> vx, vy, w;
  sim.full_step_velocities(vx, vy, w);
  std::vector<double> x, y, fvx, fvy, fw, dy;
  const UserUnits& u = units_;
  const auto length = [&](double v) { return v * u.length; };
  const auto velocity = [&](double v) { return v * u.velocity(); };
  gather_in_id_order(g, g.x, x, length);
  gather_in_id_order(g, g.y, y, length);
  gather_in_id_order(g, vx, fvx, velocity);
  gather_in_id_order(g, vy, fvy, velocity);
  gather_in_id_order(g, w, fw, [&](double v) { return v / u.time; });
  gather_in_id_order(g, g.displacement_y, dy, length);
  PendingOutput::Frame f{
      sim.step,
      sim.time * u.time,
      {{sim.box.length * u.length, 0.0}, {sim.box.offset * u.length, sim.box.height * u.length}},
      std::move(x),
      std::move(y),
      std::move(fvx),
      std::move(fvy),
      std::move(fw)};
  pending_.frames.push_back(std::move(f));
  pending_.rows.push_back({"frame_displacement_y", sim.step, sim.time * u.time, std::move(dy)});
  ++frames_written_;
}

std::unique_ptr<io::H5mdWriter> OutputRecorder::open_run_file() const {
  return std::make_unique<io::H5mdWriter>(
      io::H5mdWriter::open_for_append(path_, grain_count_, run_file_units(units_)));
}

void OutputRecorder::flush() {
  if (pending_.empty()) return;
  auto writer = open_run_file();
  for (const auto& f : pending_.frames)
    writer->append_frame(f.step, f.time, f.edges, f.x, f.y, f.vx, f.vy, f.omega);
  for (const auto& r : pending_.rows) writer->append_observable(r.name, r.step, r.time, r.value);
  written_rows_ = writer->row_counts();
  writer->close();
  pending_ = {};
}

void OutputRecorder::resume_output(const std::string& config_text) {
  // config.toml records what runs: a resume that changed a free key (checkpoint_operation.h)
  // replaces it.
  const auto config_path = path_.parent_path() / "config.toml";
  std::ifstream existing(config_path, std::ios::binary);
  const std::string old_text((std::istreambuf_iterator<char>(existing)),
                             std::istreambuf_iterator<char>());
  if (old_text != config_text) io::write_text_atomically(config_path, config_text);
  // run.h5 may hold rows appended after this checkpoint (a flush just before a kill): cut them.
  auto writer = open_run_file();
  writer->truncate(checkpoint_rows_);
  written_rows_ = writer->row_counts();
  writer->close();
}

}  // namespace shearcell
