#include "src/engine/run_driver.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "src/config/config_loader.h"
#include "src/core/errors.h"
#include "src/engine/block_statistics.h"
#include "src/engine/online_analysis.h"
#include "src/engine/scene.h"
#include "src/engine/scene_builder.h"
#include "src/engine/simulation.h"
#include "src/engine/snapshot_schedule.h"
#include "src/engine/steady_state.h"
#include "src/engine/state_archive.h"
#include "src/io/checkpoint_file.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {
namespace {

std::atomic<int> g_stop_signal{0};
extern "C" void handle_stop_signal(int sig) { g_stop_signal.store(sig); }

enum class Phase : std::int64_t { Prepare = 0, Steady = 1, Measure = 2, Done = 3 };
const char* phase_name(Phase p) {
  switch (p) {
    case Phase::Prepare: return "prepare";
    case Phase::Steady: return "steady";
    case Phase::Measure: return "measure";
    case Phase::Done: return "done";
  }
  return "?";
}

/// Running sums of the samples of one observable row, one steady-state window, or the measure.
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

/// Rows and frames waiting to be appended to run.h5. The file is opened, appended and closed only
/// when a checkpoint is written (and at the end), so a process killed between checkpoints leaves
/// run.h5 closed and consistent, holding at least the rows its last checkpoint recorded.
struct PendingOutput {
  struct Row {
    std::string name;
    std::int64_t step;
    double time;
    std::vector<double> value;
  };
  struct Frame {
    std::int64_t step;
    double time;
    double edges[2][2];
    std::vector<double> x, y, vx, vy, omega;
  };
  std::vector<Row> rows;
  std::vector<Frame> frames;
  bool empty() const { return rows.empty() && frames.empty(); }
};

class RunDriver {
 public:
  RunDriver(const SceneConfig& config, const RunOptions& options)
      : scene_(resolve_scene(config)), options_(options) {
    const SceneConfig& c = scene_.config;
    int threads = options.threads > 0 ? options.threads : static_cast<int>(c.run.threads);
    if (threads == 0) {
      threads = automatic_thread_count(scene_.grain_count, omp_get_num_procs());
    }
    omp_set_num_threads(threads);
    threads_ = omp_get_max_threads();
    const std::int64_t blocks = std::clamp<std::int64_t>(std::llround(std::floor(c.run.measure_strain)), 5, 25);
    for (auto* b : measure_blocks()) *b = BlockAccumulator(static_cast<std::size_t>(blocks));
    config_text_ = to_toml(c);
  }

  int execute();

 private:
  std::vector<BlockAccumulator*> measure_blocks() {
    return {&block_stress_xy_, &block_stress_yy_, &block_packing_, &block_coordination_,
            &block_fluctuation_sq_, &block_kinetic_};
  }
  void prepare_output();
  void set_up_fresh();
  void start_shear();
  void start_measure();
  void finish();
  void measure_duties();
  void on_sample(const Sample& s);
  void after_step();
  void write_observable_row(const Sample& last);
  void write_frame();
  void write_checkpoint();
  std::unique_ptr<io::H5mdWriter> open_run_file();
  void flush_output();
  void load_checkpoint();
  void write_summary();
  void print_progress(bool force);
  template <class A>
  void visit(A& a);

  Scene scene_;
  RunOptions options_;
  int threads_ = 1;
  std::string config_text_;
  Simulation sim_;
  std::mt19937_64 rng_;
  Phase phase_ = Phase::Prepare;
  PendingOutput pending_;
  std::map<std::string, std::int64_t> written_rows_;  ///< run.h5's row counts after the last flush
  std::unique_ptr<OnlineAnalysis> analysis_;

  // Preparation.
  double settled_since_ = -1;  ///< time since which the pressure has stayed within 2 % of P
  // Steady state.
  SteadyStateDetector steady_;
  bool steady_detected_ = false;
  double steady_strain_ = 0;
  // Measurement.
  double measure_start_strain_ = 0, measure_start_time_ = 0;
  std::int64_t measure_start_step_ = 0;
  SampleSums measure_sums_;
  BlockAccumulator block_stress_xy_, block_stress_yy_, block_packing_, block_coordination_,
      block_fluctuation_sq_, block_kinetic_;
  std::vector<double> frame_offsets_;  ///< frame strains since the start of the window
  std::int64_t frames_written_ = 0;
  // Observable rows.
  SampleSums row_;
  std::int64_t row_start_step_ = 0;
  // Wall time, summed over the processes of a resumed run.
  double wall_seconds_ = 0, measure_wall_seconds_ = 0;
  double analysis_wall_seconds_ = 0;  ///< of it, in the online analyses (measured window)
  std::int64_t measure_steps_ = 0;
  std::chrono::steady_clock::time_point wall_mark_, last_progress_, last_checkpoint_;
  std::int64_t progress_step_ = 0;
  double progress_rate_ = 0;
};

template <class A>
void RunDriver::visit(A& a) {
  // Engine state.
  Grains& g = sim_.grains;
  auto arrays = g.real_arrays();
  const auto names = Grains::real_array_names();
  for (std::size_t k = 0; k < arrays.size(); ++k) a.reals(std::string("grains/") + names[k], *arrays[k]);
  a.integers("grains/id", g.id);
  NeighborList& l = sim_.list;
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
  a.real("box/length", sim_.box.length);
  a.real("box/height", sim_.box.height);
  a.real("box/offset", sim_.box.offset);
  a.real("box/shear_rate", sim_.box.shear_rate);
  a.integer("sim/control", sim_.control);
  a.real("sim/velocity_decay_time", sim_.velocity_decay_time);
  a.integer("sim/step", sim_.step);
  a.real("sim/time", sim_.time);
  a.real("sim/strain", sim_.strain);
  a.real("sim/filtered_stress_yy", sim_.filtered_stress_yy);
  a.real("sim/filtered_pressure", sim_.filtered_pressure);
  std::int64_t pending = sim_.sample_pending;
  a.integer("sim/sample_pending", pending);
  sim_.sample_pending = pending != 0;
  PairSums& ps = sim_.pending_pair_sums;
  a.real("sim/pending_virial_xx", ps.virial_xx);
  a.real("sim/pending_virial_xy", ps.virial_xy);
  a.real("sim/pending_virial_yx", ps.virial_yx);
  a.real("sim/pending_virial_yy", ps.virial_yy);
  a.integer("sim/pending_contacts", ps.contacts);
  a.integer("sim/crossings", sim_.crossings);
  // Driver state.
  std::string rng_text;
  if constexpr (!A::kLoading) {
    std::ostringstream s;
    s << rng_;
    rng_text = s.str();
  }
  a.text("driver/rng", rng_text);
  if constexpr (A::kLoading) {
    std::istringstream s(rng_text);
    s >> rng_;
  }
  a.integer("driver/phase", phase_);
  a.real("driver/settled_since", settled_since_);
  steady_.visit(a, "driver/steady/");
  std::int64_t detected = steady_detected_;
  a.integer("driver/steady_detected", detected);
  steady_detected_ = detected != 0;
  a.real("driver/steady_strain", steady_strain_);
  a.real("driver/measure_start_strain", measure_start_strain_);
  a.real("driver/measure_start_time", measure_start_time_);
  a.integer("driver/measure_start_step", measure_start_step_);
  measure_sums_.visit(a, "driver/measure/");
  const char* block_names[] = {"stress_xy", "stress_yy", "packing", "coordination", "fluctuation_sq",
                               "kinetic"};
  auto blocks = measure_blocks();
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    std::vector<double> sums = blocks[k]->sums();
    std::vector<std::int64_t> counts = blocks[k]->counts();
    a.reals(std::string("driver/blocks/") + block_names[k] + "/sums", sums);
    a.integers(std::string("driver/blocks/") + block_names[k] + "/counts", counts);
    if constexpr (A::kLoading) blocks[k]->restore(sums, counts);
  }
  a.integer("driver/frames_written", frames_written_);
  row_.visit(a, "driver/row/");
  a.integer("driver/row_start_step", row_start_step_);
  a.real("driver/wall_seconds", wall_seconds_);
  a.real("driver/measure_wall_seconds", measure_wall_seconds_);
  a.real("driver/analysis_wall_seconds", analysis_wall_seconds_);
  a.integer("driver/measure_steps", measure_steps_);
  std::int64_t has_analysis = analysis_ != nullptr;
  a.integer("driver/has_analysis", has_analysis);
  if constexpr (A::kLoading) {
    if (has_analysis && !analysis_) analysis_ = std::make_unique<OnlineAnalysis>(scene_, sim_);
  }
  if (analysis_) analysis_->visit(a);
}

void RunDriver::prepare_output() {
  namespace fs = std::filesystem;
  const fs::path dir = options_.out_dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("--out " + dir.string() + ": cannot create the output directory (" + ec.message() + ")");
  const fs::path probe = dir / ".shearcell-write-test";
  {
    std::ofstream f(probe);
    f << "probe";
    if (!f) throw InputError("--out " + dir.string() + ": the output directory is not writable");
  }
  fs::remove(probe, ec);
  const bool has_run = fs::exists(dir / "checkpoint.h5") || fs::exists(dir / "run.h5");
  if (!options_.resume && has_run)
    throw InputError("--out " + dir.string() + " already holds a run (checkpoint.h5 or run.h5): " +
                     "pass --resume to continue it, or choose another --out");
  if (options_.resume && !fs::exists(dir / "checkpoint.h5"))
    throw InputError("--resume: " + (dir / "checkpoint.h5").string() + " does not exist");
}

void RunDriver::set_up_fresh() {
  const SceneConfig& c = scene_.config;
  rng_.seed(static_cast<std::uint64_t>(c.run.seed));
  const std::vector<double> diameters = draw_diameters(scene_.grain_count, c.grains.polydispersity, rng_);
  make_grains(sim_.grains, diameters, scene_.simulation.friction);
  // Random placement at a low packing in a cell of the target's shape, then compression.
  double area = 0;
  for (double d : diameters) area += std::numbers::pi * d * d / 4.0;
  const double initial_packing = 0.4;
  const double scale = std::sqrt(area / initial_packing / (scene_.length * scene_.height));
  sim_.box = {scene_.length * scale, scene_.height * scale, 0.0, 0.0};
  place_randomly(sim_.grains, sim_.box.length, sim_.box.height, rng_);
  sim_.set_parameters(scene_.simulation);
  sim_.control = c.flow.pressure_control ? CellControl::IsotropicPressure : CellControl::IsotropicCompression;
  sim_.velocity_decay_time = 1.0;  // t_i: the grains settle instead of rattling
  sim_.prime();
  phase_ = Phase::Prepare;
}

void RunDriver::start_shear() {
  const SceneConfig& c = scene_.config;
  sim_.box.shear_rate = scene_.shear_rate;
  sim_.control = c.flow.pressure_control ? CellControl::NormalStress : CellControl::Fixed;
  sim_.velocity_decay_time = 0;
  sim_.strain = 0;
  // A linear velocity profile, with the rotation of the affine flow.
  sim_.sync_velocity_estimates();
  Grains& g = sim_.grains;
  for (std::size_t k = 0; k < g.size(); ++k) {
    g.vx[k] = g.vx_est[k] = streaming_velocity(sim_.box, g.y[k]);
    g.vy[k] = g.vy_est[k] = 0.0;
    if (g.rotates()) g.omega[k] = g.omega_est[k] = -0.5 * scene_.shear_rate;
  }
  sim_.filtered_stress_yy = sim_.filtered_pressure;
  sim_.recompute_forces();
  phase_ = Phase::Steady;
  steady_ = SteadyStateDetector();
}

void RunDriver::start_measure() {
  phase_ = Phase::Measure;
  steady_strain_ = sim_.strain;
  measure_start_strain_ = sim_.strain;
  measure_start_time_ = sim_.time;
  measure_start_step_ = sim_.step;
  const SceneConfig& c = scene_.config;
  if (c.analysis.msd || c.analysis.vortices) {
    analysis_ = std::make_unique<OnlineAnalysis>(scene_, sim_);
    analysis_->start(sim_);
  }
  measure_duties();  // the window's first frame, MSD origin and any snapshot at strain 0
}

void RunDriver::measure_duties() {
  const SceneConfig& c = scene_.config;
  // The frame strains are snapshot_schedule.h's, so snapshots chosen among frames coincide with them.
  if (frame_offsets_.empty() && c.output.frame_interval && *c.output.frame_interval > 0)
    frame_offsets_ = frame_strains(c.run.measure_strain, *c.output.frame_interval);
  if (frames_written_ < static_cast<std::int64_t>(frame_offsets_.size()) &&
      sim_.strain >= measure_start_strain_ + frame_offsets_[frames_written_])
    write_frame();
  if (analysis_) {
    const auto t0 = std::chrono::steady_clock::now();
    analysis_->after_step(sim_);
    analysis_wall_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

void RunDriver::on_sample(const Sample& s) {
  row_.add(s);
  if (s.step - row_start_step_ >= scene_.observable_steps) write_observable_row(s);
  if (phase_ == Phase::Steady) steady_.add(s.packing_fraction, s.stress_xy, s.stress_yy);
  if (phase_ == Phase::Measure) {
    measure_sums_.add(s);
    const double progress = (s.strain - measure_start_strain_) / scene_.config.run.measure_strain;
    const auto blocks = block_stress_yy_.blocks();
    const std::size_t b = static_cast<std::size_t>(std::clamp(progress, 0.0, 1.0) * static_cast<double>(blocks));
    block_stress_xy_.add(b, s.stress_xy);
    block_stress_yy_.add(b, s.stress_yy);
    block_packing_.add(b, s.packing_fraction);
    block_coordination_.add(b, s.coordination);
    block_fluctuation_sq_.add(b, s.velocity_fluctuation * s.velocity_fluctuation);
    block_kinetic_.add(b, s.kinetic_energy);
  }
}

void RunDriver::write_observable_row(const Sample& last) {
  if (row_.count == 0) return;
  const double n = row_.count;
  const UserUnits& u = scene_.units;
  const double t = last.time * u.time;
  auto row = [&](const char* name, std::vector<double> value) {
    pending_.rows.push_back({name, last.step, t, std::move(value)});
  };
  row("strain", {last.strain});
  row("phase", {static_cast<double>(phase_)});
  row("cell_height", {row_.height / n * u.length});
  row("offset", {last.offset * u.length});
  row("stress", {row_.stress_xx / n * u.stress, row_.stress_xy / n * u.stress, row_.stress_yx / n * u.stress,
                 row_.stress_yy / n * u.stress});
  row("packing_fraction", {row_.packing / n});
  row("coordination", {row_.coordination / n});
  // Per grain, in the user's energy unit P d^2 (per unit thickness).
  row("kinetic_energy", {row_.kinetic / n * u.stress * u.length * u.length});
  row_ = {};
  row_start_step_ = last.step;
}

void RunDriver::write_frame() {
  const Grains& g = sim_.grains;
  const std::size_t n = g.size();
  AlignedVector<double> vx, vy, w;
  sim_.full_step_velocities(vx, vy, w);
  std::vector<double> x(n), y(n), fvx(n), fvy(n), fw(n), dy(n);
  const UserUnits& u = scene_.units;
  for (std::size_t k = 0; k < n; ++k) {
    const auto id = static_cast<std::size_t>(g.id[k]);
    x[id] = g.x[k] * u.length;
    y[id] = g.y[k] * u.length;
    fvx[id] = vx[k] * u.velocity();
    fvy[id] = vy[k] * u.velocity();
    fw[id] = w[k] / u.time;
    dy[id] = g.displacement_y[k] * u.length;
  }
  PendingOutput::Frame f{sim_.step, sim_.time * u.time,
                         {{sim_.box.length * u.length, 0.0}, {sim_.box.offset * u.length, sim_.box.height * u.length}},
                         std::move(x), std::move(y), std::move(fvx), std::move(fvy), std::move(fw)};
  pending_.frames.push_back(std::move(f));
  pending_.rows.push_back({"frame_displacement_y", sim_.step, sim_.time * u.time, std::move(dy)});
  ++frames_written_;
}

void RunDriver::after_step() {
  const SceneConfig& c = scene_.config;
  switch (phase_) {
    case Phase::Prepare: {
      if (c.flow.pressure_control) {
        const bool near = std::fabs(sim_.filtered_pressure - 1.0) < 0.02;
        if (!near) settled_since_ = -1;
        else if (settled_since_ < 0) settled_since_ = sim_.time;
        // Settled: the pressure has stayed within 2 % of P for 5 t_i (or the cap was reached).
        if ((settled_since_ >= 0 && sim_.time - settled_since_ > 5.0) || sim_.time > 2000.0) start_shear();
      } else {
        const bool reached = sim_.packing_fraction() >= *c.flow.packing_fraction * (1 - 1e-12);
        if (!reached) settled_since_ = -1;
        else if (settled_since_ < 0) settled_since_ = sim_.time;
        if (settled_since_ >= 0 && sim_.time - settled_since_ > 2.0) start_shear();
      }
      break;
    }
    case Phase::Steady: {
      if (c.run.steady_strain) {
        if (sim_.strain >= *c.run.steady_strain) start_measure();
        break;
      }
      // Auto: the statistical rule of steady_state.h, judged at the end of every block.
      if (sim_.strain < steady_.next_block_end()) break;
      const bool steady = steady_.close_block();
      if (steady) steady_detected_ = true;
      if (steady || sim_.strain >= c.run.steady_strain_max) start_measure();
      break;
    }
    case Phase::Measure: {
      measure_duties();
      if (sim_.strain >= measure_start_strain_ + c.run.measure_strain) finish();
      break;
    }
    case Phase::Done:
      break;
  }
}

void RunDriver::finish() { phase_ = Phase::Done; }

std::unique_ptr<io::H5mdWriter> RunDriver::open_run_file() {
  return std::make_unique<io::H5mdWriter>(
      io::H5mdWriter::open_for_append(options_.out_dir / "run.h5", scene_.grain_count));
}

void RunDriver::flush_output() {
  if (pending_.empty()) return;
  auto writer = open_run_file();
  for (const auto& f : pending_.frames) writer->append_frame(f.step, f.time, f.edges, f.x, f.y, f.vx, f.vy, f.omega);
  for (const auto& r : pending_.rows) writer->append_observable(r.name, r.step, r.time, r.value);
  written_rows_ = writer->row_counts();
  writer->close();
  pending_ = {};
}

void RunDriver::write_checkpoint() {
  flush_output();
  io::CheckpointData data;
  sim_.sync_velocity_estimates();
  SavingArchive a(data);
  visit(a);
  data.texts["config"] = config_text_;
  for (const auto& [name, rows] : written_rows_) data.integers["writer_rows/" + name] = {rows};
  write_checkpoint_atomically(options_.out_dir / "checkpoint.h5", data);
  last_checkpoint_ = std::chrono::steady_clock::now();
}

void RunDriver::load_checkpoint() {
  const auto path = options_.out_dir / "checkpoint.h5";
  const io::CheckpointData data = io::read_checkpoint(path);
  const auto it = data.texts.find("config");
  if (it == data.texts.end()) throw InputError(path.string() + ": not a shearcell run checkpoint (no config)");
  // The checkpointed run must be the same scene; only the thread count may change.
  auto without_threads = [](const std::string& text) {
    std::istringstream in(text);
    std::string line, out;
    while (std::getline(in, line))
      if (line.rfind("threads", 0) != 0) out += line + "\n";
    return out;
  };
  if (without_threads(it->second) != without_threads(config_text_)) {
    std::istringstream a(it->second), b(config_text_);
    std::string la, lb;
    while (std::getline(a, la) && std::getline(b, lb))
      if (la != lb && la.rfind("threads", 0) != 0) break;
    throw InputError("--resume: the config differs from the checkpointed run's (checkpoint has '" + la +
                     "', the config gives '" + lb + "')");
  }
  sim_.sync_velocity_estimates();  // the loaded arrays, not an earlier grain view, are the state
  sim_.grains.resize(static_cast<std::size_t>(scene_.grain_count), scene_.simulation.friction);
  sim_.set_parameters(scene_.simulation);  // the analyses read the step while loading
  LoadingArchive a(data, path.string());
  try {
    visit(a);
  } catch (const std::invalid_argument& e) {
    throw InputError(path.string() + ": corrupted or foreign checkpoint (" + e.what() + ")");
  }
  if (sim_.grains.size() != static_cast<std::size_t>(scene_.grain_count))
    throw InputError(path.string() + ": the checkpoint holds " + std::to_string(sim_.grains.size()) +
                     " grains, the config " + std::to_string(scene_.grain_count));
  sim_.set_parameters(scene_.simulation);  // again: the grain area comes from the loaded radii
  sim_.list.index_pairs(sim_.grains);
  if (!sim_.list.force_sums_fit(sim_.grains.size()))
    throw InputError(path.string() +
                     ": corrupted checkpoint (its force sums do not match its neighbour list)");
  std::map<std::string, std::int64_t> rows;
  for (const auto& [name, value] : data.integers)
    if (name.rfind("writer_rows/", 0) == 0) rows[name.substr(12)] = value.at(0);
  // run.h5 may hold rows appended after this checkpoint (a flush just before a kill): cut them.
  auto writer = open_run_file();
  writer->truncate(rows);
  written_rows_ = writer->row_counts();
  writer->close();
}

void RunDriver::print_progress(bool force) {
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_progress_).count();
  if (!force && since < 2.0) return;
  const double rate = static_cast<double>(sim_.step - progress_step_) * static_cast<double>(sim_.grains.size()) /
                      std::max(since, 1e-9);
  progress_rate_ = rate;
  last_progress_ = now;
  progress_step_ = sim_.step;
  if (options_.quiet) return;
  const SceneConfig& c = scene_.config;
  std::string target = "-", eta = "-";
  const double strain_per_second = rate / static_cast<double>(sim_.grains.size()) * sim_.parameters().dt * scene_.shear_rate;
  auto fmt_eta = [](double seconds) {
    char b[64];
    if (!std::isfinite(seconds) || seconds < 0) return std::string("-");
    std::snprintf(b, sizeof b, "%dh%02dm%02ds", static_cast<int>(seconds / 3600), static_cast<int>(seconds / 60) % 60,
                  static_cast<int>(seconds) % 60);
    return std::string(b);
  };
  double strain_shown = sim_.strain;
  if (phase_ == Phase::Steady) {
    const double end = c.run.steady_strain ? *c.run.steady_strain : c.run.steady_strain_max;
    target = c.run.steady_strain ? std::to_string(end) : "auto";
    eta = fmt_eta((end - sim_.strain + c.run.measure_strain) / strain_per_second) + (c.run.steady_strain ? "" : " (at most)");
  } else if (phase_ == Phase::Measure) {
    strain_shown = sim_.strain - measure_start_strain_;
    target = std::to_string(c.run.measure_strain);
    eta = fmt_eta((c.run.measure_strain - strain_shown) / strain_per_second);
  }
  std::fprintf(stderr, "[%s] t = %.4g t_i  strain %.3f / %s  sigma_yy/P %.3f  phi %.4f  %.3g particle-steps/s  ETA %s\n",
               phase_name(phase_), sim_.time, strain_shown, target.c_str(),
               phase_ == Phase::Prepare ? sim_.filtered_pressure : sim_.filtered_stress_yy,
               sim_.packing_fraction(), rate, eta.c_str());
}

void RunDriver::write_summary() {
  const SceneConfig& c = scene_.config;
  io::SummaryJson j;
  const double n = static_cast<double>(sim_.grains.size());
  j.set("grains", static_cast<std::int64_t>(sim_.grains.size()));
  j.set("inertial_number_target", c.flow.pressure_control ? c.flow.inertial_number : NAN);
  const auto [syy, syy_err] = block_stress_yy_.mean_and_error();
  // I from the measured sigma_yy: gamma_dot d sqrt(rho / sigma_yy), in units where P = 1.
  const auto [inertial, inertial_err] = BlockAccumulator::mean_and_error(
      {&block_stress_yy_}, [&](const std::vector<double>& m) { return scene_.shear_rate / std::sqrt(m[0]); });
  j.set("inertial_number", inertial);
  j.set("inertial_number_err", inertial_err);
  j.set("pressure_ratio", syy);
  j.set("pressure_ratio_err", syy_err);
  // Compression-positive stress: a flow with v_x growing with y carries sigma_xy < 0, so the
  // effective friction is -sigma_xy / sigma_yy.
  const auto [mu, mu_err] = BlockAccumulator::mean_and_error(
      {&block_stress_xy_, &block_stress_yy_}, [](const std::vector<double>& m) { return -m[0] / m[1]; });
  j.set("effective_friction", mu);
  j.set("effective_friction_err", mu_err);
  const auto [phi, phi_err] = block_packing_.mean_and_error();
  j.set("packing_fraction", phi);
  j.set("packing_fraction_err", phi_err);
  const auto [z, z_err] = block_coordination_.mean_and_error();
  j.set("coordination", z);
  j.set("coordination_err", z_err);
  j.set("cell_height", measure_sums_.count > 0 ? measure_sums_.height / measure_sums_.count : sim_.box.height);
  j.set("cell_length", sim_.box.length);
  j.set("strain_steady", steady_strain_);
  j.set("steady_detected", c.run.steady_strain ? true : steady_detected_);
  // Where MSER put the end of the transient (the measurement starts later, at strain_steady).
  j.set("steady_truncation_strain", c.run.steady_strain ? NAN : steady_.truncation_strain());
  j.set("transient_wall_fraction", wall_seconds_ > 0 ? 1.0 - measure_wall_seconds_ / wall_seconds_ : NAN);
  j.set("strain_measured", sim_.strain - measure_start_strain_);
  j.set("steps", sim_.step);
  j.set("wall_seconds", wall_seconds_);
  j.set("particle_steps_per_second",
        measure_wall_seconds_ > 0 ? n * static_cast<double>(measure_steps_) / measure_wall_seconds_ : NAN);
  j.set("threads", static_cast<std::int64_t>(threads_));
  j.set("timestep", sim_.parameters().dt);
  j.set("shear_rate", scene_.shear_rate);
  const double gd = scene_.shear_rate;
  const auto [dv2, dv2_err] = BlockAccumulator::mean_and_error(
      {&block_fluctuation_sq_}, [&](const std::vector<double>& m) { return std::sqrt(m[0]) / gd; });
  j.set("velocity_fluctuation", dv2);
  j.set("velocity_fluctuation_err", dv2_err);
  j.set("list_builds", sim_.list.builds);
  j.set("boundary_crossings", sim_.crossings);
  if (analysis_) {
    flush_output();
    auto writer = open_run_file();
    const auto t0 = std::chrono::steady_clock::now();
    analysis_->report(j, *writer);
    analysis_wall_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    writer->close();
    // What the analyses cost: their share of the measured window's wall time.
    j.set("analysis_wall_seconds", analysis_wall_seconds_);
    j.set("analysis_cost_fraction", analysis_wall_seconds_ / measure_wall_seconds_);
  }
  j.write_atomically(options_.out_dir / "summary.json");
}

int RunDriver::execute() {
  namespace fs = std::filesystem;
  prepare_output();
  if (options_.resume) {
    load_checkpoint();
  } else {
    {
      std::ofstream f(options_.out_dir / "config.toml");
      f << config_text_;
      if (!f) throw RunError("cannot write " + (options_.out_dir / "config.toml").string());
    }
    set_up_fresh();
    std::vector<double> diameters(sim_.grains.size());
    for (std::size_t k = 0; k < sim_.grains.size(); ++k)
      diameters[static_cast<std::size_t>(sim_.grains.id[k])] = 2.0 * sim_.grains.radius[k] * scene_.units.length;
    io::H5mdWriter writer =
        io::H5mdWriter::create(options_.out_dir / "run.h5", scene_.grain_count, diameters, SHEARCELL_VERSION);
    writer.declare_observable("stress", {2, 2});
    written_rows_ = writer.row_counts();
    writer.close();
  }
  const auto start = std::chrono::steady_clock::now();
  wall_mark_ = last_progress_ = last_checkpoint_ = start;
  progress_step_ = sim_.step;
  const double checkpoint_seconds = scene_.config.output.checkpoint_minutes * 60.0;
  long long steps_here = 0;
  auto sample_hook = [this](const Sample& s) { on_sample(s); };
  auto account_wall = [&] {
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - wall_mark_).count();
    wall_seconds_ += dt;
    wall_mark_ = now;
    return dt;
  };
  while (phase_ != Phase::Done) {
    const Phase before = phase_;
    const std::int64_t step_before = sim_.step;
    sim_.advance(sample_hook);
    after_step();
    if (before == Phase::Measure) ++measure_steps_;
    ++steps_here;
    if ((sim_.step & 63) == 0 || phase_ != before) {
      const double dt = account_wall();
      if (before == Phase::Measure) measure_wall_seconds_ += dt;
      (void)step_before;
      if (!std::isfinite(sim_.box.height) || !std::isfinite(sim_.filtered_stress_yy))
        throw RunError("the simulation became unstable (non-finite cell height or stress) at step " +
                       std::to_string(sim_.step));
      print_progress(false);
      const int sig = g_stop_signal.load();
      const bool time_for_checkpoint =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint_).count() >= checkpoint_seconds;
      if (sig != 0 || (options_.stop_after_steps >= 0 && steps_here >= options_.stop_after_steps)) {
        write_checkpoint();
        if (!options_.quiet) std::fprintf(stderr, "stopped at step %lld: checkpoint written; continue with --resume\n",
                                          static_cast<long long>(sim_.step));
        return sig == SIGTERM ? 143 : (sig != 0 ? 130 : 0);
      }
      if (time_for_checkpoint) write_checkpoint();
    }
  }
  const double dt = account_wall();
  (void)dt;
  print_progress(true);
  flush_output();
  write_summary();
  write_checkpoint();
  return 0;
}

}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, handle_stop_signal);
  std::signal(SIGTERM, handle_stop_signal);
}

int automatic_thread_count(std::int64_t grains, int cores) {
  return static_cast<int>(std::clamp<std::int64_t>(grains / kGrainsPerAutomaticThread, 1, std::max(cores, 1)));
}

int run_scene(const SceneConfig& config, const RunOptions& options) {
  RunDriver driver(config, options);
  return driver.execute();
}

}  // namespace shearcell
