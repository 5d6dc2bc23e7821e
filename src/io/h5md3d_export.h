#pragma once
// Saved frames as a 3D H5MD 1.1 file that MDAnalysis (2.4) opens as it is:
// mda.Universe("trajectory.h5md"). Its H5MD reader accepts only 3-dimensional boxes, finds the
// atom count in /particles/trajectory, recognises the file by the .h5md name, and converts units
// it knows (refusing a file without them). So the copy holds
//
//   /h5md                           @version = [1, 1], author, creator, modules/units@system
//   /particles/trajectory
//     box                           @dimension = 3, @boundary = [periodic, periodic, none]
//       edges/{step,time,value}     value (T, 3, 3): rows a = (L, 0, 0), b = (offset, H, 0),
//                                   c = (0, 0, 1)
//     position/{step,time,value}    value (T, N, 3), z = 0
//     velocity/{step,time,value}    value (T, N, 3), v_z = 0
//     angular_velocity/{...}        value (T, N, 3): (0, 0, omega)
//     vortex_label/{...}            value (T, N) int64: the snapshot's labels, -1 on other frames
//                                   (only when the run holds vortex labels)
//     diameter (N), id (N)
//
// with run.h5's numbers unchanged and labelled in MDAnalysis's own base units, so that it converts
// nothing: "Angstrom" stands for run.h5's length unit, "ps" for its time unit (with the config's
// defaults, one mean diameter d and one inertial time t_i). The unit attributes are variable-length
// strings, which h5py hands to MDAnalysis as str (fixed-length ones arrive as bytes and are not
// recognised).
#include <cstdint>
#include <filesystem>
#include <span>

#include "src/io/h5md_writer.h"
#include "src/io/vortex_labels.h"

namespace shearcell::io {

/// Writes `frames` (indices among the reader's frames) to a new file at `path`. Throws RunError
/// when the file cannot be written, InputError when the run file cannot be read.
void write_h5md3d(const H5mdReader& reader, std::span<const std::int64_t> frames,
                  const VortexLabels& labels, const std::filesystem::path& path);

}  // namespace shearcell::io
