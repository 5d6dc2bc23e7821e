#include "src/engine/analysis_operation.h"

namespace shearcell {

void AnalysisOperation::start(const RunContext& run) {
  const AnalysisConfig& c = run.scene.config.analysis;
  if (!c.msd && !c.vortices && !c.tracking) return;
  analysis_ = std::make_unique<OnlineAnalysis>(run.scene, run.sim, run.window_layout_strain,
                                               run.scene.config.run.measure_strain);
  analysis_->start(run.sim);
}

void AnalysisOperation::extend(const RunContext& run) {
  if (!analysis_) return;
  timed([&] {
    analysis_->extend_to(run.scene.config.run.measure_strain);
    analysis_->take_due_snapshots(run.sim);
  });
}

void AnalysisOperation::after_step(const RunContext& run) {
  if (analysis_) timed([&] { analysis_->after_step(run.sim); });
}

void AnalysisOperation::report(io::SummaryJson& summary, io::H5mdWriter& writer) {
  if (analysis_) timed([&] { analysis_->report(summary, writer); });
}

}  // namespace shearcell
