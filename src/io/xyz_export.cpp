#include "src/io/xyz_export.h"

#include <string>
#include <vector>

#include "src/core/shortest_text.h"

namespace shearcell::io {

void write_xyz(const H5mdReader& reader, std::span<const std::int64_t> frames,
               const VortexLabels& labels, std::ostream& out) {
  const std::vector<double> diameters = reader.diameters();
  const std::vector<std::int64_t> ids = reader.ids();
  const auto grains = static_cast<std::size_t>(reader.grain_count());
  std::string text;
  for (const std::int64_t index : frames) {
    const H5mdFrame frame = reader.read_frame(index);
    const std::span<const std::int64_t> vortex = labels.at_step(frame.step);
    const auto& e = frame.edges;  // [[L, 0], [offset, H]]
    text.clear();
    text += std::to_string(grains) + "\n";
    text += "Lattice=\"" + shortest_text(e[0][0]) + " " + shortest_text(e[0][1]) + " 0 " +
            shortest_text(e[1][0]) + " " + shortest_text(e[1][1]) + " 0 0 0 1\"";
    text += " Properties=id:I:1:pos:R:2:radius:R:1:velo:R:2:vortex:I:1 pbc=\"T T F\"";
    text += " Time=" + shortest_text(frame.time) + " Step=" + std::to_string(frame.step) +
            " Frame=" + std::to_string(index) + " VortexSnapshot=" + (vortex.empty() ? "F" : "T") +
            "\n";
    for (std::size_t i = 0; i < grains; ++i) {
      text += std::to_string(ids[i]);
      for (const double value :
           {frame.x[i], frame.y[i], 0.5 * diameters[i], frame.vx[i], frame.vy[i]}) {
        text += ' ';
        text += shortest_text(value);
      }
      text += ' ';
      text += std::to_string(vortex.empty() ? std::int64_t{-1} : vortex[i]);
      text += '\n';
    }
    out << text;
  }
}

}  // namespace shearcell::io
