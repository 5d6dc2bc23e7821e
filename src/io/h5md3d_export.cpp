#include "src/io/h5md3d_export.h"

#include <array>
#include <string>
#include <vector>

#include "src/io/hdf5.h"

namespace shearcell::io {
namespace {

constexpr std::string_view kLengthUnit = "Angstrom";
constexpr std::string_view kTimeUnit = "ps";
constexpr std::string_view kVelocityUnit = "Angstrom ps-1";
constexpr std::string_view kAngularVelocityUnit = "ps-1";

// One time series of the copy: its three datasets, grown a frame at a time.
struct Series {
  h5::Dataset step, time, value;
};

template <class T>
Series create_series(const h5::Group& particles, const std::string& name,
                     std::vector<hsize_t> row_shape, std::string_view value_unit) {
  const h5::Group group = h5::require_group(particles, name);
  Series series{h5::create_extendable_dataset<std::int64_t>(group, "step", {}),
                h5::create_extendable_dataset<double>(group, "time", {}),
                h5::create_extendable_dataset<T>(group, "value", row_shape)};
  h5::write_variable_length_attribute(series.time, "unit", kTimeUnit);
  if (!value_unit.empty()) h5::write_variable_length_attribute(series.value, "unit", value_unit);
  return series;
}

template <class T>
void append(const Series& series, std::int64_t step, double time, std::span<const T> row) {
  h5::append_rows<T>(series.value, row);
  h5::append_rows<double>(series.time, std::span(&time, 1));
  h5::append_rows<std::int64_t>(series.step, std::span(&step, 1));
}

void write_contents(const h5::File& file, const H5mdReader& reader,
                    std::span<const std::int64_t> frames, const VortexLabels& labels) {
  const auto grains = static_cast<std::size_t>(reader.grain_count());

  const h5::Group h5md = h5::require_group(file, "h5md");
  const std::array<std::int64_t, 2> version = {1, 1};
  h5::write_attribute(h5md, "version", std::span<const std::int64_t>(version));
  h5::write_variable_length_attribute(h5::require_group(h5md, "author"), "name", "shearcell");
  const h5::Group creator = h5::require_group(h5md, "creator");
  h5::write_variable_length_attribute(creator, "name", "shearcell export");
  h5::write_variable_length_attribute(creator, "version", SHEARCELL_VERSION);
  const h5::Group units = h5::require_group(h5md, "modules/units");
  const std::array<std::int64_t, 2> units_version = {1, 0};
  h5::write_attribute(units, "version", std::span<const std::int64_t>(units_version));
  h5::write_variable_length_attribute(
      units, "system",
      "MDAnalysis base units as labels: Angstrom stands for the run's length unit (the mean "
      "diameter d with the config's defaults), ps for its time unit (t_i); values unconverted");

  const h5::Group particles = h5::require_group(file, "particles/trajectory");
  const h5::Group box = h5::require_group(particles, "box");
  h5::write_attribute(box, "dimension", std::int64_t{3});
  const std::array<std::string, 3> boundary = {"periodic", "periodic", "none"};
  h5::write_attribute(box, "boundary", std::span<const std::string>(boundary));

  const std::array<hsize_t, 1> per_grain = {static_cast<hsize_t>(grains)};
  const h5::Dataset diameter =
      h5::write_dataset<double>(particles, "diameter", reader.diameters(), per_grain);
  h5::write_variable_length_attribute(diameter, "unit", kLengthUnit);
  h5::write_dataset<std::int64_t>(particles, "id", reader.ids(), per_grain);

  const hsize_t n = grains;
  const Series edges = create_series<double>(box, "edges", {3, 3}, kLengthUnit);
  const Series position = create_series<double>(particles, "position", {n, 3}, kLengthUnit);
  const Series velocity = create_series<double>(particles, "velocity", {n, 3}, kVelocityUnit);
  const Series angular =
      create_series<double>(particles, "angular_velocity", {n, 3}, kAngularVelocityUnit);
  Series vortex;
  const bool has_labels = labels.snapshot_count() > 0;
  if (has_labels) vortex = create_series<std::int64_t>(particles, "vortex_label", {n}, "");

  std::vector<double> row(3 * grains);
  std::vector<std::int64_t> label_row(grains);
  for (const std::int64_t index : frames) {
    const H5mdFrame frame = reader.read_frame(index);
    const auto& e = frame.edges;  // [[L, 0], [offset, H]]
    const std::array<double, 9> cell = {e[0][0], e[0][1], 0.0, e[1][0], e[1][1],
                                        0.0,     0.0,     0.0, 1.0};
    append<double>(edges, frame.step, frame.time, cell);
    const auto padded = [&](std::span<const double> a, std::span<const double> b,
                            std::span<const double> c) {
      for (std::size_t i = 0; i < grains; ++i) {
        row[3 * i] = a.empty() ? 0.0 : a[i];
        row[3 * i + 1] = b.empty() ? 0.0 : b[i];
        row[3 * i + 2] = c.empty() ? 0.0 : c[i];
      }
      return std::span<const double>(row);
    };
    append<double>(position, frame.step, frame.time, padded(frame.x, frame.y, {}));
    append<double>(velocity, frame.step, frame.time, padded(frame.vx, frame.vy, {}));
    append<double>(angular, frame.step, frame.time, padded({}, {}, frame.omega));
    if (has_labels) {
      const std::span<const std::int64_t> snapshot = labels.at_step(frame.step);
      for (std::size_t i = 0; i < grains; ++i) label_row[i] = snapshot.empty() ? -1 : snapshot[i];
      append<std::int64_t>(vortex, frame.step, frame.time, label_row);
    }
  }
}

}  // namespace

void write_h5md3d(const H5mdReader& reader, std::span<const std::int64_t> frames,
                  const VortexLabels& labels, const std::filesystem::path& path) {
  h5::File file = h5::create_file(path);
  write_contents(file, reader, frames, labels);  // every group and dataset is closed on return
  file.close();
}

}  // namespace shearcell::io
