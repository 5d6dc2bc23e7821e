#include "src/engine/window_lengthening.h"

#include <cstdio>
#include <string>

#include "src/config/config_schema.h"
#include "src/core/errors.h"
#include "src/engine/block_statistics.h"

namespace shearcell {
namespace {

std::string strain_text(double v) {
  return config_schema::format_real(v, false);
}
/// A strain computed here (not typed by the user), to ten digits.
std::string rounded_strain_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", v);
  return text;
}

}  // namespace

void check_lengthening(double layout_strain, double checkpointed_strain, double requested) {
  const double width = layout_strain / static_cast<double>(measure_block_count(layout_strain));
  const auto next = [&](int k) {
    const auto blocks = extended_block_count(layout_strain, checkpointed_strain);
    return rounded_strain_text(static_cast<double>(blocks.value_or(0) + k) * width);
  };
  const std::string allowed = "allowed: " + strain_text(checkpointed_strain) +
                              " (as checkpointed) or longer, in whole blocks of " +
                              rounded_strain_text(width) + " strain (" + next(1) + ", " + next(2) +
                              ", ...)";
  if (requested < checkpointed_strain)
    throw InputError("--resume: run.measure_strain = " + strain_text(requested) +
                     " is shorter than the checkpointed run's measured window (" +
                     strain_text(checkpointed_strain) +
                     "), which has begun: what was measured stays; " + allowed);
  if (!extended_block_count(layout_strain, requested))
    throw InputError("--resume: run.measure_strain = " + strain_text(requested) +
                     " does not end on a block of the measured window, whose blocks are " +
                     rounded_strain_text(width) + " strain wide (run.measure_strain = " +
                     strain_text(layout_strain) + " when it opened); " + allowed);
}

}  // namespace shearcell
