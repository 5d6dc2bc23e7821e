#pragma once
// The vortex labels a run file holds (/analysis/vortices/{labels,label_steps}), looked up by the
// step of a saved frame: a frame is a vortex snapshot when a label row has its step.
#include <cstdint>
#include <span>
#include <vector>

#include "src/io/h5md_writer.h"

namespace shearcell::io {

class VortexLabels {
 public:
  /// Reads the labels of `reader`'s file; a run without vortex snapshots gives an empty set.
  explicit VortexLabels(const H5mdReader& reader);

  std::size_t snapshot_count() const { return steps_.size(); }
  /// The labels (one per grain, id order; -1 outside any vortex) of the snapshot taken at `step`,
  /// or an empty span when no snapshot was taken there.
  std::span<const std::int64_t> at_step(std::int64_t step) const;

 private:
  std::size_t grains_ = 0;
  std::vector<std::int64_t> steps_;
  std::vector<std::int64_t> labels_;  // (snapshots, grains), row-major
};

}  // namespace shearcell::io
