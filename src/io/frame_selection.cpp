#include "src/io/frame_selection.h"

#include <algorithm>
#include <charconv>
#include <optional>
#include <string>

#include "src/core/errors.h"

namespace shearcell::io {
namespace {

[[noreturn]] void refuse(std::string_view spec, const std::string& reason) {
  throw InputError("--frames " + std::string(spec) + ": " + reason +
                   " (allowed: FIRST:LAST:STEP, FIRST:LAST or N, non-negative integers, LAST "
                   "excluded, STEP at least 1)");
}

// An empty field is nullopt; anything but a whole non-negative decimal number is refused.
std::optional<std::int64_t> parse_field(std::string_view spec, std::string_view field) {
  if (field.empty()) return std::nullopt;
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error != std::errc() || end != field.data() + field.size() || value < 0)
    refuse(spec, "'" + std::string(field) + "' is not a non-negative integer");
  return value;
}

}  // namespace

std::vector<std::int64_t> select_frames(std::string_view spec, std::int64_t frame_count) {
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const std::size_t colon = spec.find(':', start);
    fields.push_back(spec.substr(start, colon == std::string_view::npos ? colon : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  if (fields.size() > 3) refuse(spec, "more than three fields");

  std::int64_t first = 0, last = frame_count, step = 1;
  if (fields.size() == 1) {
    if (const auto only = parse_field(spec, fields[0])) {
      first = *only;
      last = *only + 1;
    }
  } else {
    first = parse_field(spec, fields[0]).value_or(0);
    last = std::min(parse_field(spec, fields[1]).value_or(frame_count), frame_count);
    if (fields.size() == 3) step = parse_field(spec, fields[2]).value_or(1);
    if (step == 0) refuse(spec, "STEP is 0");
  }
  if (first >= frame_count)
    refuse(spec, "FIRST is " + std::to_string(first) + " but the run holds " +
                     std::to_string(frame_count) + " frames (0.." +
                     std::to_string(frame_count - 1) + ")");
  std::vector<std::int64_t> frames;
  for (std::int64_t k = first; k < last; k += step) frames.push_back(k);
  if (frames.empty()) refuse(spec, "it selects no frame (LAST is not above FIRST)");
  return frames;
}

}  // namespace shearcell::io
