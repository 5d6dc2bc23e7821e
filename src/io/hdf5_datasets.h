#pragma once
// Datasets: fixed-size ones written whole, and time series that grow one row at a time, read
// whole or by rows.
#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "src/io/hdf5_handles.h"

namespace shearcell::h5 {

// Element types supported by the templates: double, std::int64_t, std::uint8_t.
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

namespace detail {

/// The HDF5 types of an element type, in memory and on disk.
template <class T>
struct Element;
template <>
struct Element<double> {
  static hid_t in_memory() { return H5T_NATIVE_DOUBLE; }
  static hid_t on_disk() { return H5T_IEEE_F64LE; }
};
template <>
struct Element<std::int64_t> {
  static hid_t in_memory() { return H5T_NATIVE_INT64; }
  static hid_t on_disk() { return H5T_STD_I64LE; }
};
template <>
struct Element<std::uint8_t> {
  static hid_t in_memory() { return H5T_NATIVE_UINT8; }
  static hid_t on_disk() { return H5T_STD_U8LE; }
};

/// "(2, 3)", "(4,)" or "()": a shape as Python writes it, for messages and descriptions.
std::string shape_text(std::span<const hsize_t> shape);

}  // namespace detail
}  // namespace shearcell::h5
