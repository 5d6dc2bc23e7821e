#pragma once
// The online analyses (OnlineAnalysis: the MSD and the vortex statistics) as an operation of the
// run: started with the measured window, run after each of its steps (the analyses pick their own
// sample and snapshot steps), reported into the summary and run.h5 at the end; their wall time is
// kept, summed over the processes of a resumed run.
#include <chrono>
#include <memory>

#include "src/engine/online_analysis.h"
#include "src/engine/run_context.h"
#include "src/engine/trigger.h"

namespace shearcell {

class AnalysisOperation {
 public:
  /// Every step of the measured window.
  static Trigger trigger() { return Trigger::periodic(1); }
  /// At the start of the measured window: the analyses the config asks for, if any.
  void start(const RunContext& run);
  /// True when after_step has work at this step (OnlineAnalysis::parallel_work_due).
  bool due(const RunContext& run) const {
    return analysis_ != nullptr && analysis_->parallel_work_due(run.sim);
  }
  void after_step(const RunContext& run);
  /// A window lengthened on resume (RunContext::window_layout_strain): the analyses run on to
  /// run.measure_strain, and take what the loaded state is already due (OnlineAnalysis).
  void extend(const RunContext& run);
  /// The analyses' summary keys and /analysis arrays (nothing when none ran).
  void report(io::SummaryJson& summary, io::H5mdWriter& writer);
  bool active() const { return analysis_ != nullptr; }
  double wall_seconds() const { return wall_seconds_; }

  template <class A>
  void visit(A& a, const RunContext& run) {
    a.real("driver/analysis_wall_seconds", wall_seconds_);
    std::int64_t has_analysis = analysis_ != nullptr;
    a.integer("driver/has_analysis", has_analysis);
    if constexpr (A::kLoading) {
      if (has_analysis && !analysis_)
        analysis_ = std::make_unique<OnlineAnalysis>(run.scene, run.sim, run.window_layout_strain,
                                                     run.window_loaded_strain);
    }
    if (analysis_) analysis_->visit(a);
  }

 private:
  template <class F>
  void timed(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    wall_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  std::unique_ptr<OnlineAnalysis> analysis_;
  double wall_seconds_ = 0;  ///< in the analyses (measured window)
};

}  // namespace shearcell
