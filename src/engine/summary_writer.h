#pragma once
// summary.json: the measured window's statistics, gathered from its stress samples (block
// statistics: the window is cut into 5..25 equal strain blocks and standard errors are the spread
// of block means; a window lengthened on resume appends blocks of the same width), written when
// the run is done, with the analyses' results.
#include <vector>

#include "src/engine/analysis_operation.h"
#include "src/engine/block_statistics.h"
#include "src/engine/output_recorder.h"
#include "src/engine/phase_control.h"
#include "src/engine/progress_meter.h"
#include "src/engine/run_context.h"

namespace shearcell {

class SummaryWriter {
 public:
  explicit SummaryWriter(const RunContext& run);
  /// When it writes: once the phases are done.
  static bool due(const PhaseControl& phases) { return phases.done(); }
  /// A window lengthened on resume (RunContext::window_layout_strain): blocks of the laid-out
  /// width appended up to run.measure_strain (a whole number of them: checked before).
  void extend(const RunContext& run);
  /// Every stress sample: into the measured window's sums and blocks.
  void on_sample(const Sample& s, const RunContext& run, const PhaseControl& phases);
  /// Writes summary.json (and, through the analyses, /analysis in run.h5), its `warnings`
  /// (run_warnings.h) last; returns what it wrote.
  io::SummaryJson write(const RunContext& run, const PhaseControl& phases,
                        const ProgressMeter& progress, OutputRecorder& recorder,
                        AnalysisOperation& analyses);

  const SampleSums& measure_sums() const { return measure_sums_; }

  template <class A>
  void visit(A& a) {
    measure_sums_.visit(a, "driver/measure/");
    const char* names[] = {"stress_xy",    "stress_yy",      "packing",
                           "coordination", "fluctuation_sq", "kinetic"};
    auto blocks = measure_blocks();
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      std::vector<double> sums = blocks[k]->sums();
      std::vector<std::int64_t> counts = blocks[k]->counts();
      a.reals(std::string("driver/blocks/") + names[k] + "/sums", sums);
      a.integers(std::string("driver/blocks/") + names[k] + "/counts", counts);
      if constexpr (A::kLoading) blocks[k]->restore(sums, counts);
    }
  }

 private:
  std::vector<BlockAccumulator*> measure_blocks() {
    return {&block_stress_xy_,    &block_stress_yy_,      &block_packing_,
            &block_coordination_, &block_fluctuation_sq_, &block_kinetic_};
  }
  void write_statistics(io::SummaryJson& j, const RunContext& run) const;

  SampleSums measure_sums_;
  BlockAccumulator block_stress_xy_, block_stress_yy_, block_packing_, block_coordination_,
      block_fluctuation_sq_, block_kinetic_;
};

}  // namespace shearcell
