#include "src/io/hdf5_datasets.h"

#include <algorithm>
#include <functional>
#include <numeric>

#include "src/core/errors.h"
#include "src/io/hdf5_errors.h"
#include "src/io/hdf5_files.h"

namespace shearcell::h5 {

using detail::check;
using detail::check_id;
using detail::check_on;
using detail::Element;
using detail::fail_on;
using detail::file_name_of;
using detail::intermediate_group_creation;
using detail::object_path_of;
using detail::shape_text;

namespace {

hsize_t product(std::span<const hsize_t> dims) {
  return std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
}

}  // namespace

std::string detail::shape_text(std::span<const hsize_t> shape) {
  std::string text = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(shape[i]);
  }
  if (shape.size() == 1) text += ",";
  return text + ")";
}

Dataset open_dataset(Location location, std::string_view path) {
  const std::string name(path);
  return Dataset(check_id(H5Dopen2(location.id(), name.c_str(), H5P_DEFAULT), location.id(),
                          "cannot open dataset", path));
}

template <class T>
Dataset create_extendable_dataset(Location location, std::string_view path,
                                  std::span<const hsize_t> row_shape, hsize_t chunk_rows) {
  if (std::find(row_shape.begin(), row_shape.end(), hsize_t{0}) != row_shape.end()) {
    throw RunError("cannot create dataset '" + std::string(path) + "' with an empty row shape");
  }
  // About 32 KiB per chunk: large enough that HDF5's per-chunk index costs stay small, small
  // enough that short runs do not carry megabytes of empty chunk space.
  constexpr hsize_t kTargetChunkBytes = hsize_t{32} * 1024;
  const hsize_t row_bytes = product(row_shape) * sizeof(T);
  if (chunk_rows == 0) chunk_rows = std::clamp<hsize_t>(kTargetChunkBytes / row_bytes, 1, 4096);

  std::vector<hsize_t> dims{0};
  std::vector<hsize_t> max_dims{H5S_UNLIMITED};
  std::vector<hsize_t> chunk{chunk_rows};
  for (hsize_t extent : row_shape) {
    dims.push_back(extent);
    max_dims.push_back(extent);
    chunk.push_back(extent);
  }
  const int rank = static_cast<int>(dims.size());
  Dataspace space(check_id(H5Screate_simple(rank, dims.data(), max_dims.data()), location.id(),
                           "cannot create dataspace for", path));
  PropertyList creation(
      check_id(H5Pcreate(H5P_DATASET_CREATE), location.id(), "cannot create properties for", path));
  check(H5Pset_chunk(creation.id(), rank, chunk.data()), location.id(), "cannot chunk", path);
  PropertyList links = intermediate_group_creation();
  const std::string name(path);
  return Dataset(check_id(H5Dcreate2(location.id(), name.c_str(), Element<T>::on_disk(), space.id(),
                                     links.id(), creation.id(), H5P_DEFAULT),
                          location.id(), "cannot create dataset", path));
}

template <class T>
void append_rows(const Dataset& dataset, std::span<const T> rows) {
  const std::vector<hsize_t> shape = shape_of(dataset);
  if (shape.empty()) fail_on(dataset, "cannot append rows to the scalar dataset");
  const hsize_t row_size = product(std::span(shape).subspan(1));
  if (rows.size() % row_size != 0) {
    throw RunError("cannot append " + std::to_string(rows.size()) + " values to '" +
                   object_path_of(dataset.id()) + "' in '" + file_name_of(dataset.id()) +
                   "': rows hold " + std::to_string(row_size) + " values");
  }
  const hsize_t new_rows = rows.size() / row_size;
  if (new_rows == 0) return;

  std::vector<hsize_t> new_shape = shape;
  new_shape[0] += new_rows;
  check_on(H5Dset_extent(dataset.id(), new_shape.data()), dataset, "cannot extend");
  std::vector<hsize_t> start(shape.size(), 0);
  start[0] = shape[0];
  std::vector<hsize_t> count = shape;
  count[0] = new_rows;
  const int rank = static_cast<int>(shape.size());
  Dataspace file_space(H5Dget_space(dataset.id()));
  if (!file_space.valid()) fail_on(dataset, "cannot inspect");
  check_on(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                               nullptr),
           dataset, "cannot select rows of");
  Dataspace memory_space(H5Screate_simple(rank, count.data(), nullptr));
  if (!memory_space.valid()) fail_on(dataset, "cannot create memory dataspace for");
  check_on(H5Dwrite(dataset.id(), Element<T>::in_memory(), memory_space.id(), file_space.id(),
                    H5P_DEFAULT, rows.data()),
           dataset, "cannot write rows to");
}

void resize_rows(const Dataset& dataset, hsize_t rows) {
  std::vector<hsize_t> shape = shape_of(dataset);
  if (shape.empty()) fail_on(dataset, "cannot resize the scalar dataset");
  shape[0] = rows;
  check_on(H5Dset_extent(dataset.id(), shape.data()), dataset, "cannot resize");
}

std::vector<hsize_t> shape_of(const Dataset& dataset) {
  Dataspace space(H5Dget_space(dataset.id()));
  if (!space.valid()) fail_on(dataset, "cannot inspect");
  const int rank = H5Sget_simple_extent_ndims(space.id());
  if (rank < 0) fail_on(dataset, "cannot inspect");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.id(), dims.data(), nullptr) < 0) {
    fail_on(dataset, "cannot inspect");
  }
  return dims;
}

hsize_t row_count(const Dataset& dataset) {
  const std::vector<hsize_t> shape = shape_of(dataset);
  return shape.empty() ? 1 : shape.front();
}

template <class T>
Dataset write_dataset(Location location, std::string_view path, std::span<const T> data,
                      std::span<const hsize_t> shape) {
  if ((shape.empty() ? 1 : product(shape)) != data.size()) {
    throw RunError("cannot write dataset '" + std::string(path) + "': its shape " +
                   shape_text(shape) + " does not hold " + std::to_string(data.size()) + " values");
  }
  Dataspace space(shape.empty()
                      ? H5Screate(H5S_SCALAR)
                      : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr));
  check_id(space.id(), location.id(), "cannot create dataspace for", path);
  PropertyList links = intermediate_group_creation();
  const std::string name(path);
  Dataset dataset(check_id(H5Dcreate2(location.id(), name.c_str(), Element<T>::on_disk(),
                                      space.id(), links.id(), H5P_DEFAULT, H5P_DEFAULT),
                           location.id(), "cannot create dataset", path));
  if (!data.empty()) {
    check_on(
        H5Dwrite(dataset.id(), Element<T>::in_memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
        dataset, "cannot write");
  }
  return dataset;
}

template <class T>
std::vector<T> read_all(const Dataset& dataset) {
  const std::vector<hsize_t> shape = shape_of(dataset);
  std::vector<T> values(shape.empty() ? 1 : product(shape));
  if (!values.empty()) {
    check_on(H5Dread(dataset.id(), Element<T>::in_memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                     values.data()),
             dataset, "cannot read");
  }
  return values;
}

template <class T>
std::vector<T> read_rows(const Dataset& dataset, hsize_t first, hsize_t count) {
  const std::vector<hsize_t> shape = shape_of(dataset);
  if (shape.empty() || first + count > shape[0] || first + count < first) {
    throw RunError("cannot read rows [" + std::to_string(first) + ", " +
                   std::to_string(first + count) + ") of '" + object_path_of(dataset.id()) +
                   "' in '" + file_name_of(dataset.id()) + "': it has " +
                   std::to_string(shape.empty() ? 0 : shape[0]) + " rows");
  }
  std::vector<hsize_t> start(shape.size(), 0);
  start[0] = first;
  std::vector<hsize_t> counts = shape;
  counts[0] = count;
  std::vector<T> values(product(counts));
  if (values.empty()) return values;
  Dataspace file_space(H5Dget_space(dataset.id()));
  if (!file_space.valid()) fail_on(dataset, "cannot inspect");
  check_on(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr,
                               counts.data(), nullptr),
           dataset, "cannot select rows of");
  Dataspace memory_space(H5Screate_simple(static_cast<int>(counts.size()), counts.data(), nullptr));
  if (!memory_space.valid()) fail_on(dataset, "cannot create memory dataspace for");
  check_on(H5Dread(dataset.id(), Element<T>::in_memory(), memory_space.id(), file_space.id(),
                   H5P_DEFAULT, values.data()),
           dataset, "cannot read");
  return values;
}

#define SHEARCELL_INSTANTIATE_DATASET_FUNCTIONS(T)                                  \
  template Dataset create_extendable_dataset<T>(Location, std::string_view,         \
                                                std::span<const hsize_t>, hsize_t); \
  template void append_rows<T>(const Dataset&, std::span<const T>);                 \
  template Dataset write_dataset<T>(Location, std::string_view, std::span<const T>, \
                                    std::span<const hsize_t>);                      \
  template std::vector<T> read_all<T>(const Dataset&);                              \
  template std::vector<T> read_rows<T>(const Dataset&, hsize_t, hsize_t);
SHEARCELL_INSTANTIATE_DATASET_FUNCTIONS(double)
SHEARCELL_INSTANTIATE_DATASET_FUNCTIONS(std::int64_t)
SHEARCELL_INSTANTIATE_DATASET_FUNCTIONS(std::uint8_t)
#undef SHEARCELL_INSTANTIATE_DATASET_FUNCTIONS

std::string type_description(const Dataset& dataset) {
  Datatype type(H5Dget_type(dataset.id()));
  if (!type.valid()) fail_on(dataset, "cannot inspect");
  const std::string bits = std::to_string(8 * H5Tget_size(type.id()));
  switch (H5Tget_class(type.id())) {
    case H5T_FLOAT:
      return "float" + bits;
    case H5T_INTEGER:
      return (H5Tget_sign(type.id()) == H5T_SGN_NONE ? "uint" : "int") + bits;
    case H5T_STRING:
      return "string";
    default:
      return "other";
  }
}

}  // namespace shearcell::h5
