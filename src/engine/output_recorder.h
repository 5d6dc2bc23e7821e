#pragma once
// The observable rows and the frames of run.h5. A row averages the stress samples of
// `output.observable_interval` contact durations (a trigger on the samples' steps); the frames are
// taken at `output.frame_interval` strains from the start of the measured window (a trigger on the
// strain). Both wait in a buffer: run.h5 is opened, appended and closed only when a checkpoint is
// written (and at the end), so a process killed between checkpoints leaves run.h5 closed and
// consistent, holding at least the rows its last checkpoint recorded.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/engine/run_context.h"
#include "src/engine/trigger.h"
#include "src/io/h5md_writer.h"

namespace shearcell {

/// Rows and frames waiting to be appended to run.h5.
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

class OutputRecorder {
 public:
  explicit OutputRecorder(const RunContext& run);
  /// Refuses (InputError) an output directory that cannot be written, holds a run without
  /// --resume, or holds no checkpoint with it; before any work.
  /// Throws InputError, saying why and what to do, unless `dir` holds a checkpoint to resume.
  static void require_checkpoint(const std::filesystem::path& dir);
  static void check_directory(const RunOptions& options);
  /// A fresh run: config.toml and an empty run.h5 with the grains' diameters.
  void create_files(const RunContext& run, const std::string& config_text);
  /// Every stress sample: into the current row, which is closed when its trigger fires.
  void on_sample(const Sample& s, Phase phase);
  /// After every step of the measured window: a frame when its strain is reached.
  void after_step(const RunContext& run, double measure_start_strain);
  /// Appends what is pending to run.h5.
  void flush();
  std::unique_ptr<io::H5mdWriter> open_run_file() const;
  /// After a checkpoint was loaded: cuts run.h5 back to the rows that checkpoint recorded.
  void resume_output(const std::string& config_text);

  const Trigger& row_trigger() const { return row_trigger_; }
  /// The strain of the next frame (infinite when every frame is taken).
  Trigger frame_trigger(double measure_start_strain) const;
  const PendingOutput& pending() const { return pending_; }
  std::int64_t frames_written() const { return frames_written_; }

  template <class A>
  void visit(A& a) {
    a.integer("driver/frames_written", frames_written_);
    row_.visit(a, "driver/row/");
    row_trigger_.visit(a, "driver/row_start_step");
    if constexpr (A::kLoading) {
      checkpoint_rows_.clear();
      const std::string prefix = "writer_rows/";
      for (const std::string& name : a.integer_names(prefix))
        a.integer(name, checkpoint_rows_[name.substr(prefix.size())]);
    } else {
      for (auto [name, rows] : written_rows_) a.integer("writer_rows/" + name, rows);
    }
  }

 private:
  void write_row(const Sample& last, Phase phase);
  void write_frame(const Simulation& sim);

  std::filesystem::path path_;
  std::int64_t grain_count_;
  UserUnits units_;
  Trigger row_trigger_;
  std::vector<double> frame_offsets_;  ///< frame strains since the start of the window
  std::int64_t frames_written_ = 0;
  SampleSums row_;
  PendingOutput pending_;
  std::map<std::string, std::int64_t> written_rows_;  ///< run.h5's row counts after the last flush
  std::map<std::string, std::int64_t> checkpoint_rows_;  ///< the loaded checkpoint's row counts
};

}  // namespace shearcell
