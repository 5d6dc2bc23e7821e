#pragma once
// Saved frames as extended XYZ (the libAtoms/QUIP convention, which OVITO and ASE read): per frame
// the grain count, a comment line of key=value pairs, then one row per grain in id order:
//
//   402
//   Lattice="L 0 0 offset H 0 0 0 1" Properties=id:I:1:pos:R:2:radius:R:1:velo:R:2:vortex:I:1
//   pbc="T T F" Time=12.5 Step=40000 Frame=3 VortexSnapshot=T
//   0 3.25 17.5 0.55 0.125 -0.5 2
//
// Lattice lists the cell vectors a = (L, 0, 0), b = (offset, H, 0), c = (0, 0, 1) one after the
// other: the sheared Lees-Edwards cell, whose image above is shifted by the offset. Positions
// stay 2 columns: OVITO maps pos's columns to Position.X and .Y and leaves Z at 0, and a reader
// of the 2D data needs no padding to strip. `vortex` is the grain's label where the frame is a
// vortex snapshot (0 the largest vortex, -1 outside any), -1 on every other frame; VortexSnapshot
// tells the two apart. Reals are the shortest text that reads back to run.h5's double exactly.
#include <cstdint>
#include <ostream>
#include <span>

#include "src/io/h5md_writer.h"
#include "src/io/vortex_labels.h"

namespace shearcell::io {

/// Writes `frames` (indices among the reader's frames) to `out`. Throws InputError on unreadable
/// frames; the caller checks the stream.
void write_xyz(const H5mdReader& reader, std::span<const std::int64_t> frames,
               const VortexLabels& labels, std::ostream& out);

}  // namespace shearcell::io
