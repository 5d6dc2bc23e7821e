#pragma once
// run.h5, laid out after H5MD 1.1 (https://www.nongnu.org/h5md/h5md.html) so generic H5MD tools
// and h5py scripts read it without knowing shearcell:
//
//   /h5md                      @version = [1, 1]
//     author                   @name = "shearcell"
//     creator                  @name = "shearcell", @version = <engine version>
//     modules/units            @version = [1, 0], @system: the symbols the unit strings use
//   /particles/grains
//     box                      @dimension = 2, @boundary = ["periodic", "periodic"]
//       edges/{step,time,value}   value (T, 2, 2): [[L, 0], [offset, H]]
//     position/{step,time,value}          value (T, N, 2)
//     velocity/{step,time,value}          value (T, N, 2)
//     angular_velocity/{step,time,value}  value (T, N)
//     diameter (N), id (N)     time-independent; frames are stored in id order, so id = 0..N-1
//   /observables/<name>/{step,time,value} value (T, row shape...), scalar rows as (T,)
//   /analysis/<path>           results of the analyses, rewritten whenever they are recomputed
//
// Every time series keeps its own step (int64) and time (float64) datasets, so each can be cut back
// on its own when a run resumes from a checkpoint. Each `time` dataset, each `value` dataset with a
// physical dimension and `diameter` carry an H5MD `unit` attribute (RunUnits); dimensionless values
// (strain, packing fraction, ...) carry none, as the H5MD units module prescribes.
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "src/io/hdf5.h"

namespace shearcell::io {

/// Attributes attached to an /analysis dataset (units, fit ranges, descriptions).
using AnalysisAttributes = std::map<std::string, std::variant<std::string, double>>;

/// The H5MD unit strings of a run file (https://www.nongnu.org/h5md/modules/units.html): unit
/// factors separated by spaces, a numeric factor first if any ("d", "0.5 d t_i-1"). An empty string
/// writes no attribute.
struct RunUnits {
  std::string system;  ///< /h5md/modules/units@system: what the unit symbols stand for
  std::string length, time, velocity, angular_velocity;
  /// Unit of each observable's values by observable name; a name not listed is dimensionless.
  std::map<std::string, std::string, std::less<>> observables;
};

/// Names of the particle time series in row_counts() and truncate().
inline constexpr std::string_view kEdgesSeries = "particles/grains/box/edges";
inline constexpr std::string_view kPositionSeries = "particles/grains/position";
inline constexpr std::string_view kVelocitySeries = "particles/grains/velocity";
inline constexpr std::string_view kAngularVelocitySeries = "particles/grains/angular_velocity";

class H5mdWriter {
 public:
  /// Creates (truncating) a run file for `grain_count` grains; every dataset with a unit in
  /// `units` gets its `unit` attribute. Throws RunError.
  static H5mdWriter create(const std::filesystem::path& path, std::int64_t grain_count,
                           std::span<const double> diameters_by_id,
                           std::string_view creator_version, RunUnits units = {});

  /// Reopens an earlier run's file to continue it; series created from here on get their units
  /// from `units`. Throws InputError when the file is missing, foreign, damaged or holds a
  /// different number of grains.
  static H5mdWriter open_for_append(const std::filesystem::path& path,
                                    std::int64_t expected_grain_count, RunUnits units = {});

  H5mdWriter(H5mdWriter&&) noexcept = default;
  H5mdWriter& operator=(H5mdWriter&&) noexcept = default;
  ~H5mdWriter() = default;

  const std::filesystem::path& path() const { return path_; }
  std::int64_t grain_count() const { return grain_count_; }

  /// Appends one frame; every array holds grain_count() values in id order. Throws RunError.
  void append_frame(std::int64_t step, double time, const double edges[2][2],
                    std::span<const double> x, std::span<const double> y,
                    std::span<const double> vx, std::span<const double> vy,
                    std::span<const double> omega);

  /// Fixes the row shape of /observables/<name> ({} for a scalar, {2, 2} for a tensor) before its
  /// first row. Declaring an existing observable again with the same shape does nothing; with
  /// another shape it throws RunError.
  void declare_observable(std::string_view name, std::vector<hsize_t> row_shape);

  /// Appends one row to /observables/<name>. An undeclared observable gets its row shape from the
  /// first row: one value is a scalar series (T,), n values a (T, n) series. Throws RunError.
  void append_observable(std::string_view name, std::int64_t step, double time,
                         std::span<const double> value_row);

  /// The group write_analysis_* write below: "analysis" (the run's own results) unless changed;
  /// `shearcell analyze` writes below "analysis/offline" so the run's results stay as they were.
  void set_analysis_group(std::string group) { analysis_group_ = std::move(group); }

  /// Writes /<analysis group>/<path> with the given shape ({} means one dimension of
  /// data.size()), replacing any earlier dataset of that name. Throws RunError.
  void write_analysis_array(std::string_view path, std::span<const double> data,
                            std::vector<hsize_t> shape, const AnalysisAttributes& attributes = {});
  /// The same for integer data (vortex labels, snapshot steps).
  void write_analysis_integers(std::string_view path, std::span<const std::int64_t> data,
                               std::vector<hsize_t> shape,
                               const AnalysisAttributes& attributes = {});

  /// Rows of every time series, keyed by path below the root ("particles/grains/position",
  /// "observables/stress", ...): what a checkpoint records to resume this file exactly.
  std::map<std::string, std::int64_t> row_counts() const;

  /// Cuts every time series back to the rows a checkpoint recorded; series missing from `rows`
  /// were created after that checkpoint and are emptied. Appending afterwards yields the datasets
  /// an uninterrupted run would have written. Throws InputError when the file holds fewer rows than
  /// recorded (it does not belong to that checkpoint).
  void truncate(const std::map<std::string, std::int64_t>& rows);

  /// Pushes buffered writes to the operating system (call before writing a checkpoint).
  void flush();
  /// Flushes and closes, reporting failures (the destructor closes silently). Throws RunError.
  void close();

 private:
  struct TimeSeries {
    h5::Dataset step;
    h5::Dataset time;
    h5::Dataset value;
    std::vector<hsize_t> row_shape;
    std::size_t row_size = 1;
    std::int64_t rows = 0;
  };

  H5mdWriter(std::filesystem::path path, h5::File file, std::int64_t grain_count, RunUnits units);
  /// The unit of a series' values ("" for a dimensionless one).
  const std::string& value_unit(std::string_view key) const;
  TimeSeries& create_series(const std::string& key, std::vector<hsize_t> row_shape);
  void load_series(const std::string& key);
  void append_row(TimeSeries& series, std::int64_t step, double time,
                  std::span<const double> value_row);

  std::filesystem::path path_;
  h5::File file_;
  std::int64_t grain_count_ = 0;
  std::string analysis_group_ = "analysis";
  RunUnits units_;
  std::map<std::string, TimeSeries, std::less<>> series_;
  std::vector<double> interleaved_;  // (N, 2) staging buffer reused by every frame
};

/// One saved frame, arrays in id order.
struct H5mdFrame {
  std::int64_t step = 0;
  double time = 0.0;
  std::array<std::array<double, 2>, 2> edges{};  // [[L, 0], [offset, H]]
  std::vector<double> x, y, vx, vy, omega;
};

/// One /observables time series; `value` holds rows of row_shape, row-major.
struct H5mdObservable {
  std::vector<std::int64_t> step;
  std::vector<double> time;
  std::vector<hsize_t> row_shape;
  std::vector<double> value;
};

/// One /analysis dataset.
struct H5mdArray {
  std::vector<hsize_t> shape;
  std::vector<double> data;
};

/// Read-only access to a run file for `shearcell analyze` and `shearcell info`. Every failure is
/// an InputError naming the file: the file was handed to us by the user.
class H5mdReader {
 public:
  /// Opens and validates the file: HDF5, H5MD 1.x written by shearcell, particle datasets present
  /// with consistent shapes.
  explicit H5mdReader(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  std::int64_t grain_count() const { return grain_count_; }
  /// Frames readable in full (an interrupted write can leave one series a row ahead).
  std::int64_t frame_count() const { return frame_count_; }
  std::string creator_version() const;

  std::vector<double> diameters() const;
  std::vector<std::int64_t> ids() const;
  H5mdFrame read_frame(std::int64_t index) const;

  /// Names below /observables (nested names joined by '/'), in name order.
  std::vector<std::string> observable_names() const;
  bool has_observable(std::string_view name) const;
  H5mdObservable read_observable(std::string_view name) const;

  bool has_analysis_array(std::string_view path) const;
  H5mdArray read_analysis_array(std::string_view path) const;
  /// An integer /analysis dataset (vortex labels, snapshot steps), row-major.
  std::vector<std::int64_t> read_analysis_integers(std::string_view path) const;

  /// Summary line plus every group, dataset (type and shape) and attribute of the file.
  std::string describe() const;

 private:
  std::filesystem::path path_;
  h5::File file_;
  std::int64_t grain_count_ = 0;
  std::int64_t frame_count_ = 0;
};

}  // namespace shearcell::io
