#include "src/io/trajectory_export.h"

#include <fstream>
#include <system_error>
#include <vector>

#include "src/core/errors.h"
#include "src/io/atomic_file.h"
#include "src/io/frame_selection.h"
#include "src/io/h5md3d_export.h"
#include "src/io/h5md_writer.h"
#include "src/io/vortex_labels.h"
#include "src/io/xyz_export.h"

namespace shearcell::io {
namespace {

namespace fs = std::filesystem;

void check_output_path(const fs::path& out, bool h5md3d) {
  std::error_code ec;
  if (fs::exists(out, ec))
    throw InputError("--out " + out.string() +
                     ": the file exists; export never overwrites (remove it or choose another "
                     "--out)");
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(parent, ec))
    throw InputError("--out " + out.string() + ": the directory " + parent.string() +
                     " does not exist");
  if (h5md3d && out.extension() != ".h5md")
    throw InputError("--out " + out.string() +
                     ": an h5md3d export must be named *.h5md (MDAnalysis recognises the format "
                     "by that extension)");
}

}  // namespace

TrajectoryExportResult export_trajectory(const TrajectoryExportRequest& request) {
  const bool xyz = request.format == "xyz";
  const bool h5md3d = request.format == "h5md3d";
  if (!xyz && !h5md3d)
    throw InputError("--format " + request.format + ": allowed are xyz and h5md3d");

  const fs::path run_file = request.run_dir / "run.h5";
  std::error_code ec;
  if (!fs::is_directory(request.run_dir, ec))
    throw InputError(request.run_dir.string() +
                     ": no such directory (export takes a run directory)");
  if (!fs::exists(run_file, ec))
    throw InputError(request.run_dir.string() + ": no run.h5 in it (not a run directory)");
  const H5mdReader reader(run_file);
  if (reader.frame_count() == 0)
    throw InputError(run_file.string() +
                     " holds no frames: export needs a run with output.frame_interval > 0");
  const std::vector<std::int64_t> frames = select_frames(request.frames, reader.frame_count());

  TrajectoryExportResult result;
  result.out = !request.out.empty()
                   ? request.out
                   : request.run_dir / (xyz ? "trajectory.xyz" : "trajectory.h5md");
  result.frames = static_cast<std::int64_t>(frames.size());
  check_output_path(result.out, h5md3d);
  const VortexLabels labels(reader);

  const fs::path temporary = temporary_path_for(result.out);
  try {
    if (xyz) {
      std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
      if (!stream) throw RunError("cannot create '" + temporary.string() + "'");
      write_xyz(reader, frames, labels, stream);
      stream.close();
      if (!stream) throw RunError("cannot write '" + temporary.string() + "'");
    } else {
      write_h5md3d(reader, frames, labels, temporary);
    }
  } catch (...) {
    fs::remove(temporary, ec);
    throw;
  }
  commit_replacement(temporary, result.out);
  return result;
}

}  // namespace shearcell::io
