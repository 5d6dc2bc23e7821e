#pragma once
// The analyses computed during the measured window: the MSD across the flow and the vortex
// statistics, fed from the engine's state without saved frames. (Filled in with the analysis
// modules of src/analysis.)
#include <random>

#include "src/engine/scene.h"
#include "src/engine/simulation.h"
#include "src/engine/state_archive.h"
#include "src/io/h5md_writer.h"
#include "src/io/summary_json.h"

namespace shearcell {

class OnlineAnalysis {
 public:
  OnlineAnalysis(const Scene& scene, const Simulation& sim) : scene_(scene) { (void)sim; }
  void start(const Simulation& sim, std::mt19937_64& rng) {
    (void)sim;
    (void)rng;
  }
  void after_step(const Simulation& sim) { (void)sim; }
  void report(io::SummaryJson& summary, io::H5mdWriter& writer) {
    (void)summary;
    (void)writer;
  }
  template <class A>
  void visit(A& a) {
    (void)a;
  }

 private:
  const Scene& scene_;
};

}  // namespace shearcell
