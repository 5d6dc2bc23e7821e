#include "src/io/vortex_labels.h"

#include <algorithm>
#include <string>

#include "src/core/errors.h"

namespace shearcell::io {

VortexLabels::VortexLabels(const H5mdReader& reader)
    : grains_(static_cast<std::size_t>(reader.grain_count())) {
  if (!reader.has_analysis_array("vortices/labels") ||
      !reader.has_analysis_array("vortices/label_steps"))
    return;
  steps_ = reader.read_analysis_integers("vortices/label_steps");
  labels_ = reader.read_analysis_integers("vortices/labels");
  if (labels_.size() != steps_.size() * grains_)
    throw InputError(
        "'" + reader.path().string() + "' is damaged: /analysis/vortices/labels holds " +
        std::to_string(labels_.size()) + " values for " + std::to_string(steps_.size()) +
        " snapshots of " + std::to_string(grains_) + " grains");
}

std::span<const std::int64_t> VortexLabels::at_step(std::int64_t step) const {
  const auto found = std::find(steps_.begin(), steps_.end(), step);
  if (found == steps_.end()) return {};
  const auto row = static_cast<std::size_t>(found - steps_.begin());
  return std::span<const std::int64_t>(labels_).subspan(row * grains_, grains_);
}

}  // namespace shearcell::io
