#pragma once
// Which of a run file's saved frames an export takes: `--frames FIRST:LAST:STEP`.
#include <cstdint>
#include <string_view>
#include <vector>

namespace shearcell::io {

/// The frame indices that `spec` selects among `frame_count` frames, in increasing order. The spec
/// reads as a Python slice of non-negative integers: FIRST:LAST:STEP or FIRST:LAST, LAST excluded
/// and clamped to the frame count, an empty field taking its default (0, the frame count, 1); a
/// single integer N selects frame N alone; an empty spec selects every frame. Throws InputError
/// naming --frames, the spec and what is allowed when it is malformed, STEP is 0, or it selects
/// no frame.
std::vector<std::int64_t> select_frames(std::string_view spec, std::int64_t frame_count);

}  // namespace shearcell::io
