#include "src/io/h5md_writer.h"

#include <algorithm>
#include <numeric>
#include <set>
#include <utility>

#include "src/core/errors.h"

namespace shearcell::io {
namespace {

constexpr std::string_view kCreatorName = "shearcell";
constexpr std::array<std::string_view, 4> kFrameSeries = {kEdgesSeries, kPositionSeries,
                                                          kVelocitySeries, kAngularVelocitySeries};

std::vector<hsize_t> frame_row_shape(std::string_view key, std::int64_t grain_count) {
  const auto grains = static_cast<hsize_t>(grain_count);
  if (key == kEdgesSeries) return {2, 2};
  if (key == kAngularVelocitySeries) return {grains};
  return {grains, 2};
}

std::string shape_text(std::span<const hsize_t> shape) {
  std::string text = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    text += (i > 0 ? ", " : "") + std::to_string(shape[i]);
  }
  return text + (shape.size() == 1 ? ",)" : ")");
}

// Names become HDF5 paths, so they must not escape their group or address it ambiguously.
void check_relative_name(std::string_view kind, std::string_view name) {
  if (!h5::is_plain_relative_path(name)) {
    throw RunError("invalid " + std::string(kind) + " name '" + std::string(name) +
                   "': use non-empty components separated by single '/'");
  }
}

[[noreturn]] void refuse_foreign(const std::filesystem::path& path, const std::string& reason) {
  throw InputError("'" + path.string() + "' is not a shearcell run file: " + reason);
}

[[noreturn]] void refuse_damaged(const std::filesystem::path& path, const std::string& reason) {
  throw InputError("'" + path.string() + "' is damaged: " + reason);
}

struct RunFileLayout {
  std::int64_t grain_count = 0;
  std::int64_t frame_count = 0;
};

// Accepts only what H5mdWriter writes, so the readers below never meet a surprise shape; every
// refusal says what is wrong.
RunFileLayout validate_run_file(const h5::File& file, const std::filesystem::path& path) {
  try {
    if (!h5::is_group(file, "h5md")) refuse_foreign(path, "it has no /h5md group (not H5MD)");
    const h5::Group h5md = h5::open_group(file, "h5md");
    if (!h5::has_attribute(h5md, "version")) {
      refuse_foreign(path, "/h5md has no version attribute (not H5MD)");
    }
    const std::vector<std::int64_t> version = h5::read_int64_array_attribute(h5md, "version");
    if (version.size() != 2 || version[0] != 1) {
      refuse_foreign(path, "it is not H5MD 1.x (/h5md version attribute is not [1, n])");
    }
    if (!h5::is_group(file, "h5md/creator") ||
        !h5::has_attribute(h5::open_group(file, "h5md/creator"), "name")) {
      refuse_foreign(path, "/h5md/creator has no name attribute");
    }
    const std::string creator =
        h5::read_string_attribute(h5::open_group(file, "h5md/creator"), "name");
    if (creator != kCreatorName) refuse_foreign(path, "it was written by '" + creator + "'");

    for (std::string_view name : {"particles/grains/diameter", "particles/grains/id"}) {
      if (!h5::is_dataset(file, name))
        refuse_damaged(path, "/" + std::string(name) + " is missing");
    }
    const std::vector<hsize_t> diameter_shape =
        h5::shape_of(h5::open_dataset(file, "particles/grains/diameter"));
    if (diameter_shape.size() != 1 || diameter_shape[0] == 0) {
      refuse_damaged(path, "/particles/grains/diameter has shape " + shape_text(diameter_shape));
    }
    RunFileLayout layout;
    layout.grain_count = static_cast<std::int64_t>(diameter_shape[0]);
    if (h5::shape_of(h5::open_dataset(file, "particles/grains/id")) != diameter_shape) {
      refuse_damaged(path, "/particles/grains/id and diameter differ in length");
    }

    std::int64_t frames = -1;
    for (std::string_view key : kFrameSeries) {
      const std::string prefix(key);
      for (std::string_view part : {"step", "time", "value"}) {
        const std::string name = prefix + "/" + std::string(part);
        if (!h5::is_dataset(file, name)) refuse_damaged(path, "/" + name + " is missing");
        const std::vector<hsize_t> shape = h5::shape_of(h5::open_dataset(file, name));
        std::vector<hsize_t> expected = {shape.empty() ? 0 : shape[0]};
        if (part == "value") {
          const std::vector<hsize_t> row = frame_row_shape(key, layout.grain_count);
          expected.insert(expected.end(), row.begin(), row.end());
        }
        if (shape != expected) {
          refuse_damaged(path, "/" + name + " has shape " + shape_text(shape) + ", expected " +
                                   shape_text(expected));
        }
        const auto rows = static_cast<std::int64_t>(shape[0]);
        frames = frames < 0 ? rows : std::min(frames, rows);
      }
    }
    layout.frame_count = frames;
    return layout;
  } catch (const RunError& error) {
    refuse_damaged(path, error.what());
  }
}

// Series below /observables: groups holding step, time and value. `incomplete` receives groups
// holding only some of them (an observable whose creation was interrupted).
std::vector<std::string> observable_series(const h5::File& file,
                                           std::vector<std::string>* incomplete = nullptr) {
  if (!h5::is_group(file, "observables")) return {};
  std::map<std::string, int> parts_by_group;
  for (const std::string& dataset : h5::dataset_paths_below(h5::open_group(file, "observables"))) {
    const std::size_t slash = dataset.rfind('/');
    if (slash == std::string::npos) continue;  // a time-independent observable: not a series
    const std::string_view leaf = std::string_view(dataset).substr(slash + 1);
    if (leaf == "step" || leaf == "time" || leaf == "value")
      ++parts_by_group[dataset.substr(0, slash)];
  }
  std::vector<std::string> complete;
  for (const auto& [group, parts] : parts_by_group) {
    if (parts == 3) {
      complete.push_back(group);
    } else if (incomplete != nullptr) {
      incomplete->push_back(group);
    }
  }
  return complete;
}

}  // namespace

// --- H5mdWriter ----------------------------------------------------------------------------------

H5mdWriter::H5mdWriter(std::filesystem::path path, h5::File file, std::int64_t grain_count,
                       RunUnits units)
    : path_(std::move(path)),
      file_(std::move(file)),
      grain_count_(grain_count),
      units_(std::move(units)) {}

const std::string& H5mdWriter::value_unit(std::string_view key) const {
  static const std::string kDimensionless;
  if (key == kEdgesSeries || key == kPositionSeries) return units_.length;
  if (key == kVelocitySeries) return units_.velocity;
  if (key == kAngularVelocitySeries) return units_.angular_velocity;
  constexpr std::string_view kObservables = "observables/";
  if (key.starts_with(kObservables)) {
    const auto found = units_.observables.find(key.substr(kObservables.size()));
    if (found != units_.observables.end()) return found->second;
  }
  return kDimensionless;
}

H5mdWriter H5mdWriter::create(const std::filesystem::path& path, std::int64_t grain_count,
                              std::span<const double> diameters_by_id,
                              std::string_view creator_version, RunUnits units) {
  if (grain_count <= 0) {
    throw RunError("cannot create '" + path.string() + "': a run needs at least one grain");
  }
  if (diameters_by_id.size() != static_cast<std::size_t>(grain_count)) {
    throw RunError("cannot create '" + path.string() +
                   "': " + std::to_string(diameters_by_id.size()) + " diameters for " +
                   std::to_string(grain_count) + " grains");
  }
  H5mdWriter writer(path, h5::create_file(path), grain_count, std::move(units));
  const h5::File& file = writer.file_;

  const h5::Group h5md = h5::require_group(file, "h5md");
  const std::array<std::int64_t, 2> version = {1, 1};
  h5::write_attribute(h5md, "version", std::span<const std::int64_t>(version));
  h5::write_attribute(h5::require_group(h5md, "author"), "name", kCreatorName);
  const h5::Group creator = h5::require_group(h5md, "creator");
  h5::write_attribute(creator, "name", kCreatorName);
  h5::write_attribute(creator, "version", creator_version);
  if (!writer.units_.system.empty()) {
    const h5::Group units_module = h5::require_group(h5md, "modules/units");
    const std::array<std::int64_t, 2> module_version = {1, 0};
    h5::write_attribute(units_module, "version", std::span<const std::int64_t>(module_version));
    h5::write_attribute(units_module, "system", writer.units_.system);
  }

  const h5::Group grains = h5::require_group(file, "particles/grains");
  const h5::Group box = h5::require_group(grains, "box");
  h5::write_attribute(box, "dimension", std::int64_t{2});
  const std::array<std::string, 2> boundary = {"periodic", "periodic"};
  h5::write_attribute(box, "boundary", std::span<const std::string>(boundary));

  const std::array<hsize_t, 1> per_grain = {static_cast<hsize_t>(grain_count)};
  const h5::Dataset diameter =
      h5::write_dataset<double>(grains, "diameter", diameters_by_id, per_grain);
  if (!writer.units_.length.empty()) h5::write_attribute(diameter, "unit", writer.units_.length);
  std::vector<std::int64_t> ids(static_cast<std::size_t>(grain_count));
  std::iota(ids.begin(), ids.end(), std::int64_t{0});
  h5::write_dataset<std::int64_t>(grains, "id", ids, per_grain);

  for (std::string_view key : kFrameSeries) {
    writer.create_series(std::string(key), frame_row_shape(key, grain_count));
  }
  return writer;
}

H5mdWriter H5mdWriter::open_for_append(const std::filesystem::path& path,
                                       std::int64_t expected_grain_count, RunUnits units) {
  h5::File file = h5::open_file(path, h5::Access::kReadWrite);
  const RunFileLayout layout = validate_run_file(file, path);
  if (layout.grain_count != expected_grain_count) {
    throw InputError("cannot resume '" + path.string() + "': it holds " +
                     std::to_string(layout.grain_count) + " grains, the checkpoint " +
                     std::to_string(expected_grain_count));
  }
  H5mdWriter writer(path, std::move(file), layout.grain_count, std::move(units));
  try {
    for (std::string_view key : kFrameSeries) writer.load_series(std::string(key));
    std::vector<std::string> incomplete;
    for (const std::string& name : observable_series(writer.file_, &incomplete)) {
      writer.load_series("observables/" + name);
    }
    // Only a crash between creating an observable's datasets leaves one partial; it postdates
    // every checkpoint, so the resumed run recreates it from scratch.
    for (const std::string& name : incomplete) h5::remove_link(writer.file_, "observables/" + name);
  } catch (const RunError& error) {
    throw InputError("cannot resume '" + path.string() + "': " + error.what());
  }
  return writer;
}

H5mdWriter::TimeSeries& H5mdWriter::create_series(const std::string& key,
                                                  std::vector<hsize_t> row_shape) {
  const h5::Group group = h5::require_group(file_, key);
  TimeSeries series;
  series.step = h5::create_extendable_dataset<std::int64_t>(group, "step", {});
  series.time = h5::create_extendable_dataset<double>(group, "time", {});
  series.value = h5::create_extendable_dataset<double>(group, "value", row_shape);
  if (!units_.time.empty()) h5::write_attribute(series.time, "unit", units_.time);
  if (const std::string& unit = value_unit(key); !unit.empty())
    h5::write_attribute(series.value, "unit", unit);
  series.row_size = std::accumulate(row_shape.begin(), row_shape.end(), std::size_t{1},
                                    [](std::size_t a, hsize_t b) { return a * b; });
  series.row_shape = std::move(row_shape);
  return series_.insert_or_assign(key, std::move(series)).first->second;
}

void H5mdWriter::load_series(const std::string& key) {
  const h5::Group group = h5::open_group(file_, key);
  TimeSeries series;
  series.step = h5::open_dataset(group, "step");
  series.time = h5::open_dataset(group, "time");
  series.value = h5::open_dataset(group, "value");
  const std::vector<hsize_t> value_shape = h5::shape_of(series.value);
  if (value_shape.empty() || h5::shape_of(series.step).size() != 1 ||
      h5::shape_of(series.time).size() != 1) {
    throw RunError("time series '/" + key + "' does not have (T, ...) shaped datasets");
  }
  series.row_shape.assign(value_shape.begin() + 1, value_shape.end());
  series.row_size = std::accumulate(series.row_shape.begin(), series.row_shape.end(),
                                    std::size_t{1}, [](std::size_t a, hsize_t b) { return a * b; });
  series.rows = static_cast<std::int64_t>(std::min(
      {h5::row_count(series.step), h5::row_count(series.time), h5::row_count(series.value)}));
  series_.insert_or_assign(key, std::move(series));
}

void H5mdWriter::append_row(TimeSeries& series, std::int64_t step, double time,
                            std::span<const double> value_row) {
  h5::append_rows<double>(series.value, value_row);
  h5::append_rows<double>(series.time, std::span(&time, 1));
  h5::append_rows<std::int64_t>(series.step, std::span(&step, 1));
  ++series.rows;
}

void H5mdWriter::append_frame(std::int64_t step, double time, const double edges[2][2],
                              std::span<const double> x, std::span<const double> y,
                              std::span<const double> vx, std::span<const double> vy,
                              std::span<const double> omega) {
  const auto grains = static_cast<std::size_t>(grain_count_);
  for (std::span<const double> values : {x, y, vx, vy, omega}) {
    if (values.size() != grains) {
      throw RunError("cannot append a frame to '" + path_.string() + "': an array holds " +
                     std::to_string(values.size()) + " values for " + std::to_string(grains) +
                     " grains");
    }
  }
  const std::array<double, 4> edge_row = {edges[0][0], edges[0][1], edges[1][0], edges[1][1]};
  append_row(series_.find(kEdgesSeries)->second, step, time, edge_row);

  interleaved_.resize(2 * grains);
  const auto append_pairs = [&](std::string_view key, std::span<const double> first,
                                std::span<const double> second) {
    for (std::size_t i = 0; i < grains; ++i) {
      interleaved_[2 * i] = first[i];
      interleaved_[2 * i + 1] = second[i];
    }
    append_row(series_.find(key)->second, step, time, interleaved_);
  };
  append_pairs(kPositionSeries, x, y);
  append_pairs(kVelocitySeries, vx, vy);
  append_row(series_.find(kAngularVelocitySeries)->second, step, time, omega);
}

void H5mdWriter::declare_observable(std::string_view name, std::vector<hsize_t> row_shape) {
  check_relative_name("observable", name);
  const std::string key = "observables/" + std::string(name);
  const auto found = series_.find(key);
  if (found == series_.end()) {
    create_series(key, std::move(row_shape));
  } else if (found->second.row_shape != row_shape) {
    throw RunError("observable '" + std::string(name) + "' in '" + path_.string() +
                   "' has rows of shape " + shape_text(found->second.row_shape) + ", not " +
                   shape_text(row_shape));
  }
}

void H5mdWriter::append_observable(std::string_view name, std::int64_t step, double time,
                                   std::span<const double> value_row) {
  const std::string key = "observables/" + std::string(name);
  auto found = series_.find(key);
  if (found == series_.end()) {
    check_relative_name("observable", name);
    std::vector<hsize_t> row_shape;
    if (value_row.size() != 1) row_shape.push_back(value_row.size());
    create_series(key, std::move(row_shape));
    found = series_.find(key);
  }
  if (value_row.size() != found->second.row_size) {
    throw RunError("observable '" + std::string(name) + "' in '" + path_.string() +
                   "' has rows of " + std::to_string(found->second.row_size) + " values, not " +
                   std::to_string(value_row.size()));
  }
  append_row(found->second, step, time, value_row);
}

namespace {
template <class T>
void write_analysis_dataset(h5::File& file, const std::string& group, std::string_view path,
                            std::span<const T> data, std::vector<hsize_t> shape,
                            const AnalysisAttributes& attributes) {
  const std::string name = group + "/" + std::string(path);
  if (h5::exists(file, name)) h5::remove_link(file, name);
  if (shape.empty()) shape.push_back(data.size());
  const h5::Dataset dataset = h5::write_dataset<T>(file, name, data, shape);
  for (const auto& entry : attributes) {
    // (No structured binding here: clang 14 cannot capture one in a lambda.)
    const std::string& key = entry.first;
    std::visit([&](const auto& held) { h5::write_attribute(dataset, key, held); }, entry.second);
  }
}
}  // namespace

void H5mdWriter::write_analysis_array(std::string_view path, std::span<const double> data,
                                      std::vector<hsize_t> shape,
                                      const AnalysisAttributes& attributes) {
  check_relative_name("analysis", path);
  write_analysis_dataset<double>(file_, analysis_group_, path, data, std::move(shape), attributes);
}

void H5mdWriter::write_analysis_integers(std::string_view path, std::span<const std::int64_t> data,
                                         std::vector<hsize_t> shape,
                                         const AnalysisAttributes& attributes) {
  check_relative_name("analysis", path);
  write_analysis_dataset<std::int64_t>(file_, analysis_group_, path, data, std::move(shape),
                                       attributes);
}

std::map<std::string, std::int64_t> H5mdWriter::row_counts() const {
  std::map<std::string, std::int64_t> rows;
  for (const auto& [key, series] : series_) rows.emplace(key, series.rows);
  return rows;
}

void H5mdWriter::truncate(const std::map<std::string, std::int64_t>& rows) {
  for (const auto& [key, count] : rows) {
    if (count != 0 && !series_.contains(key)) {
      throw InputError("cannot resume '" + path_.string() + "': it has no time series '/" + key +
                       "', which the checkpoint recorded");
    }
  }
  // Check every series before cutting any, so a refused file is left as it was.
  const auto target_of = [&rows](const std::string& key) {
    const auto recorded = rows.find(key);
    return recorded == rows.end() ? std::int64_t{0} : recorded->second;
  };
  for (const auto& [key, series] : series_) {
    const std::int64_t target = target_of(key);
    if (target < 0 || target > series.rows) {
      throw InputError("cannot resume '" + path_.string() + "': '/" + key + "' holds " +
                       std::to_string(series.rows) + " rows where the checkpoint recorded " +
                       std::to_string(target) + " (the run file does not belong to it)");
    }
  }
  for (auto& [key, series] : series_) {
    const auto target = static_cast<hsize_t>(target_of(key));
    h5::resize_rows(series.step, target);
    h5::resize_rows(series.time, target);
    h5::resize_rows(series.value, target);
    series.rows = static_cast<std::int64_t>(target);
  }
}

void H5mdWriter::flush() {
  h5::flush(file_);
}

void H5mdWriter::close() {
  if (!file_.valid()) return;
  h5::flush(file_);
  series_.clear();  // datasets first: the file closes only when nothing in it is open
  file_.close();
}

// --- H5mdReader ----------------------------------------------------------------------------------

namespace {

// The reader's files come from the user, so its failures are input errors naming the file.
template <class Read>
auto reading(const std::filesystem::path& path, const Read& read) {
  try {
    return read();
  } catch (const RunError& error) {
    throw InputError("cannot read '" + path.string() + "': " + error.what());
  }
}

}  // namespace

H5mdReader::H5mdReader(const std::filesystem::path& path)
    : path_(path), file_(h5::open_file(path, h5::Access::kReadOnly)) {
  const RunFileLayout layout = validate_run_file(file_, path_);
  grain_count_ = layout.grain_count;
  frame_count_ = layout.frame_count;
}

std::string H5mdReader::creator_version() const {
  return reading(path_, [&] {
    const h5::Group creator = h5::open_group(file_, "h5md/creator");
    return h5::has_attribute(creator, "version") ? h5::read_string_attribute(creator, "version")
                                                 : std::string();
  });
}

std::vector<double> H5mdReader::diameters() const {
  return reading(path_, [&] {
    return h5::read_all<double>(h5::open_dataset(file_, "particles/grains/diameter"));
  });
}

std::vector<std::int64_t> H5mdReader::ids() const {
  return reading(path_, [&] {
    return h5::read_all<std::int64_t>(h5::open_dataset(file_, "particles/grains/id"));
  });
}

H5mdFrame H5mdReader::read_frame(std::int64_t index) const {
  if (index < 0 || index >= frame_count_) {
    throw InputError("cannot read frame " + std::to_string(index) + " of '" + path_.string() +
                     "': it holds " + std::to_string(frame_count_) + " frames");
  }
  return reading(path_, [&] {
    const auto row = static_cast<hsize_t>(index);
    const auto read_value = [&](std::string_view key) {
      return h5::read_rows<double>(h5::open_dataset(file_, std::string(key) + "/value"), row, 1);
    };
    H5mdFrame frame;
    frame.step = h5::read_rows<std::int64_t>(
        h5::open_dataset(file_, std::string(kPositionSeries) + "/step"), row, 1)[0];
    frame.time = h5::read_rows<double>(
        h5::open_dataset(file_, std::string(kPositionSeries) + "/time"), row, 1)[0];
    const std::vector<double> edges = read_value(kEdgesSeries);
    frame.edges = {{{edges[0], edges[1]}, {edges[2], edges[3]}}};
    const auto grains = static_cast<std::size_t>(grain_count_);
    const std::vector<double> position = read_value(kPositionSeries);
    const std::vector<double> velocity = read_value(kVelocitySeries);
    frame.x.resize(grains);
    frame.y.resize(grains);
    frame.vx.resize(grains);
    frame.vy.resize(grains);
    for (std::size_t i = 0; i < grains; ++i) {
      frame.x[i] = position[2 * i];
      frame.y[i] = position[2 * i + 1];
      frame.vx[i] = velocity[2 * i];
      frame.vy[i] = velocity[2 * i + 1];
    }
    frame.omega = read_value(kAngularVelocitySeries);
    return frame;
  });
}

std::vector<std::string> H5mdReader::observable_names() const {
  return reading(path_, [&] { return observable_series(file_); });
}

bool H5mdReader::has_observable(std::string_view name) const {
  const std::vector<std::string> names = observable_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

H5mdObservable H5mdReader::read_observable(std::string_view name) const {
  if (!has_observable(name)) {
    throw InputError("'" + path_.string() + "' has no observable '" + std::string(name) + "'");
  }
  return reading(path_, [&] {
    const h5::Group group = h5::open_group(file_, "observables/" + std::string(name));
    const h5::Dataset value = h5::open_dataset(group, "value");
    H5mdObservable observable;
    observable.step = h5::read_all<std::int64_t>(h5::open_dataset(group, "step"));
    observable.time = h5::read_all<double>(h5::open_dataset(group, "time"));
    const std::vector<hsize_t> shape = h5::shape_of(value);
    if (shape.empty()) throw RunError("observable '" + std::string(name) + "' is not a series");
    observable.row_shape.assign(shape.begin() + 1, shape.end());
    // An interrupted write can leave one dataset a row ahead: keep the rows all three hold.
    const hsize_t rows =
        std::min<hsize_t>({observable.step.size(), observable.time.size(), shape[0]});
    observable.step.resize(rows);
    observable.time.resize(rows);
    observable.value = h5::read_rows<double>(value, 0, rows);
    return observable;
  });
}

bool H5mdReader::has_analysis_array(std::string_view path) const {
  return reading(path_, [&] { return h5::is_dataset(file_, "analysis/" + std::string(path)); });
}

H5mdArray H5mdReader::read_analysis_array(std::string_view path) const {
  if (!has_analysis_array(path)) {
    throw InputError("'" + path_.string() + "' has no analysis result '" + std::string(path) + "'");
  }
  return reading(path_, [&] {
    const h5::Dataset dataset = h5::open_dataset(file_, "analysis/" + std::string(path));
    return H5mdArray{h5::shape_of(dataset), h5::read_all<double>(dataset)};
  });
}

std::vector<std::int64_t> H5mdReader::read_analysis_integers(std::string_view path) const {
  if (!has_analysis_array(path)) {
    throw InputError("'" + path_.string() + "' has no analysis result '" + std::string(path) + "'");
  }
  return reading(path_, [&] {
    return h5::read_all<std::int64_t>(h5::open_dataset(file_, "analysis/" + std::string(path)));
  });
}

std::string H5mdReader::describe() const {
  return reading(path_, [&] {
    return "'" + path_.string() + "': shearcell run file (H5MD 1.1, shearcell " +
           creator_version() + "), " + std::to_string(grain_count_) + " grains, " +
           std::to_string(frame_count_) + " frames\n" + h5::describe(file_);
  });
}

}  // namespace shearcell::io
