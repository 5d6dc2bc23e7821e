#pragma once
// A thin RAII layer over the HDF5 C API: move-only handles that close themselves, and the few
// operations the run, checkpoint and analysis files need. Every HDF5 failure becomes a C++
// exception whose message names the file and the object: RunError by default (an I/O failure while
// running); open_file() and the readers built on it throw InputError, because the file they open
// was supplied by the user. HDF5's own error printing is switched off, so nothing reaches stderr
// except the one message the command line prints.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace shearcell::h5 {

namespace detail {

// Owns one HDF5 identifier and releases it with `Close`. Move-only: two owners would close twice.
template <herr_t (*Close)(hid_t)>
class UniqueId {
 public:
  UniqueId() = default;
  explicit UniqueId(hid_t id) : id_(id) {}
  UniqueId(UniqueId&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  UniqueId& operator=(UniqueId&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  UniqueId(const UniqueId&) = delete;
  UniqueId& operator=(const UniqueId&) = delete;
  ~UniqueId() { reset(); }

  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Gives up ownership without closing.
  hid_t release() noexcept { return std::exchange(id_, H5I_INVALID_HID); }
  // Destructors cannot report, so a failing close is ignored here; File::close() reports.
  void reset() noexcept {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

}  // namespace detail

class File : public detail::UniqueId<H5Fclose> {
 public:
  using UniqueId::UniqueId;
  /// Closes now and reports failure (the last buffered writes happen here). Throws RunError.
  void close();
};
class Group : public detail::UniqueId<H5Gclose> {
 public:
  using UniqueId::UniqueId;
};
class Dataset : public detail::UniqueId<H5Dclose> {
 public:
  using UniqueId::UniqueId;
};
class Dataspace : public detail::UniqueId<H5Sclose> {
 public:
  using UniqueId::UniqueId;
};
class Datatype : public detail::UniqueId<H5Tclose> {
 public:
  using UniqueId::UniqueId;
};
class Attribute : public detail::UniqueId<H5Aclose> {
 public:
  using UniqueId::UniqueId;
};
class PropertyList : public detail::UniqueId<H5Pclose> {
 public:
  using UniqueId::UniqueId;
};
// Any object opened by H5Oopen (group, dataset or named datatype).
class Object : public detail::UniqueId<H5Oclose> {
 public:
  using UniqueId::UniqueId;
};

/// Non-owning view of a place that holds links: a file (its root group) or a group.
class Location {
 public:
  Location(const File& file) : id_(file.id()) {}     // NOLINT(google-explicit-constructor)
  Location(const Group& group) : id_(group.id()) {}  // NOLINT(google-explicit-constructor)
  hid_t id() const { return id_; }

 private:
  hid_t id_;
};

/// Non-owning view of anything attributes attach to: a file's root, a group or a dataset.
class Node {
 public:
  Node(const File& file) : id_(file.id()) {}           // NOLINT(google-explicit-constructor)
  Node(const Group& group) : id_(group.id()) {}        // NOLINT(google-explicit-constructor)
  Node(const Dataset& dataset) : id_(dataset.id()) {}  // NOLINT(google-explicit-constructor)
  Node(const Object& object) : id_(object.id()) {}     // NOLINT(google-explicit-constructor)
  hid_t id() const { return id_; }

 private:
  hid_t id_;
};

/// Switches off HDF5's automatic error printing for the calling thread (the library keeps that
/// setting per thread). Every function below calls it, so callers need not.
void silence_error_printing();

// --- files ---------------------------------------------------------------------------------------

enum class Access { kReadOnly, kReadWrite };

/// Creates (or truncates) a file for writing. Throws RunError.
File create_file(const std::filesystem::path& path);

/// Opens a user-supplied file. Throws InputError naming the file and the reason: missing,
/// unreadable, not HDF5, or truncated/damaged.
File open_file(const std::filesystem::path& path, Access access);

/// True when the file exists and starts with an HDF5 signature. Never throws.
bool is_hdf5_file(const std::filesystem::path& path) noexcept;

/// Flushes every buffered write of the file to the operating system. Throws RunError.
void flush(const File& file);

/// The file name the HDF5 library associates with an open object.
std::string file_name_of(hid_t object);

// --- groups and links ----------------------------------------------------------------------------

/// True when every component of the slash-separated `path` exists below `location`.
bool exists(Location location, std::string_view path);
/// Opens an existing group. Throws RunError.
Group open_group(Location location, std::string_view path);
/// Opens the group at `path`, creating it and any missing parents. Throws RunError.
Group require_group(Location location, std::string_view path);
/// Removes a link (the space it used is not reclaimed: HDF5 does not shrink files). Throws
/// RunError.
void remove_link(Location location, std::string_view path);
/// Names of the links directly inside a group, in name order. Throws RunError.
std::vector<std::string> child_names(Location location);
/// True when the object at `path` is a dataset (false for groups or when missing).
bool is_dataset(Location location, std::string_view path);
/// True when the object at `path` is a group (false for datasets or when missing).
bool is_group(Location location, std::string_view path);
/// True for a path of non-empty components joined by single '/', none of them "." or "..": a name
/// that stays inside the group it is created in.
bool is_plain_relative_path(std::string_view path);
/// Slash-separated paths, relative to `location`, of every dataset below it, in name order.
std::vector<std::string> dataset_paths_below(Location location);

// --- datasets ------------------------------------------------------------------------------------
// Element types supported by the templates: double, std::int64_t, std::int32_t, std::uint8_t.
// They are stored little-endian (IEEE binary64 for double), so files are portable and a double
// round-trips bit for bit.

Dataset open_dataset(Location location, std::string_view path);

/// Creates a chunked dataset of shape (0, row_shape...) whose first dimension is unlimited, for
/// time series that grow one row at a time. `chunk_rows` = 0 picks chunks of about 32 KiB. Parent
/// groups are created as needed. Throws RunError.
template <class T>
Dataset create_extendable_dataset(Location location, std::string_view path,
                                  std::span<const hsize_t> row_shape, hsize_t chunk_rows = 0);

/// Appends rows at the end of the first dimension; `rows.size()` must be a multiple of the row
/// size. Throws RunError.
template <class T>
void append_rows(const Dataset& dataset, std::span<const T> rows);

/// Sets the length of the first dimension (shrinking drops the last rows). Throws RunError.
void resize_rows(const Dataset& dataset, hsize_t rows);

/// Current shape of a dataset (empty for a scalar dataset). Throws RunError.
std::vector<hsize_t> shape_of(const Dataset& dataset);
/// Length of the first dimension (1 for a scalar dataset). Throws RunError.
hsize_t row_count(const Dataset& dataset);

/// Writes a fixed-size contiguous dataset; the product of `shape` must equal `data.size()`.
/// Fails if a link of that name exists. Parent groups are created as needed. Throws RunError.
template <class T>
Dataset write_dataset(Location location, std::string_view path, std::span<const T> data,
                      std::span<const hsize_t> shape);

/// Reads a whole dataset in row-major order, converting to T. Throws RunError.
template <class T>
std::vector<T> read_all(const Dataset& dataset);

/// Reads `count` rows starting at `first` of the first dimension. Throws RunError.
template <class T>
std::vector<T> read_rows(const Dataset& dataset, hsize_t first, hsize_t count);

/// "float64", "int64", "string", ... for descriptions.
std::string type_description(const Dataset& dataset);

// --- attributes ----------------------------------------------------------------------------------
// Writing replaces an attribute of the same name. Strings are stored as fixed-length,
// NUL-terminated ASCII/UTF-8; reading also accepts variable-length strings written by other tools.

bool has_attribute(Node node, std::string_view name);
std::vector<std::string> attribute_names(Node node);

void write_attribute(Node node, std::string_view name, double value);
void write_attribute(Node node, std::string_view name, std::int64_t value);
void write_attribute(Node node, std::string_view name, std::string_view value);
void write_attribute(Node node, std::string_view name, std::span<const double> values);
void write_attribute(Node node, std::string_view name, std::span<const std::int64_t> values);
void write_attribute(Node node, std::string_view name, std::span<const std::string> values);
/// A scalar variable-length UTF-8 string: what h5py writes for a Python str and hands back as
/// one (it returns fixed-length strings as bytes), for readers that compare attributes to str.
void write_variable_length_attribute(Node node, std::string_view name, std::string_view value);

// Scalar readers also accept a one-element array; all throw RunError when missing or mistyped.
double read_double_attribute(Node node, std::string_view name);
std::int64_t read_int64_attribute(Node node, std::string_view name);
std::string read_string_attribute(Node node, std::string_view name);
std::vector<double> read_double_array_attribute(Node node, std::string_view name);
std::vector<std::int64_t> read_int64_array_attribute(Node node, std::string_view name);
std::vector<std::string> read_string_array_attribute(Node node, std::string_view name);

/// An attribute's value rendered for humans: numbers, [arrays] or "strings".
std::string attribute_as_text(Node node, std::string_view name);

// --- description ---------------------------------------------------------------------------------

/// Every group and dataset of the file (shapes and types) with their attributes, one per line,
/// for `shearcell info`. Throws RunError.
std::string describe(const File& file);

}  // namespace shearcell::h5
