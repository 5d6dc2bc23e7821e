#pragma once
// What a resumed run may do to a measured window that has begun: make it longer, keeping what
// was measured, in whole blocks of the width the window opened with (block_statistics.h).

namespace shearcell {

/// A run resumed past the start of its window with run.measure_strain = `requested`: allowed when
/// it keeps what was measured (no shorter than the checkpointed window) and ends on a block of
/// the laid-out width. Throws InputError naming the key, the value and what is allowed.
void check_lengthening(double layout_strain, double checkpointed_strain, double requested);

}  // namespace shearcell
