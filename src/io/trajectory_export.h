#pragma once
// `shearcell export DIR --format xyz|h5md3d [--frames FIRST:LAST:STEP] [--out FILE]`: the frames
// saved in a run directory's run.h5, as extended XYZ (xyz_export.h) or as a 3D H5MD copy
// (h5md3d_export.h), for viewers and libraries without a 2D H5MD reader.
#include <cstdint>
#include <filesystem>
#include <string>

namespace shearcell::io {

struct TrajectoryExportRequest {
  std::filesystem::path run_dir;
  std::string format;         ///< "xyz" or "h5md3d"
  std::string frames;         ///< FIRST:LAST:STEP (frame_selection.h); empty: every frame
  std::filesystem::path out;  ///< empty: run_dir/trajectory.xyz or run_dir/trajectory.h5md
};

struct TrajectoryExportResult {
  std::filesystem::path out;
  std::int64_t frames = 0;
};

/// Checks everything before writing (InputError naming the option, the value and what is allowed:
/// an unknown format, a bad frame spec, a directory without run.h5 or without frames, an --out
/// that exists or cannot be created, an h5md3d --out not named *.h5md), then writes the file
/// through a temporary renamed into place, so a failure leaves no partial file. Throws RunError
/// when writing fails.
TrajectoryExportResult export_trajectory(const TrajectoryExportRequest& request);

}  // namespace shearcell::io
