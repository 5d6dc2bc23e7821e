#include "src/io/hdf5.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>
#include <numeric>
#include <sstream>

#include "src/core/errors.h"
#include "src/core/shortest_text.h"

namespace shearcell::h5 {
namespace {

// --- errors --------------------------------------------------------------------------------------

herr_t keep_innermost_description(unsigned depth, const H5E_error2_t* error, void* detail) {
  // Walking upward, depth 0 is where the library detected the problem: the most specific text
  // ("truncated file: eof = ...") rather than the API's generic "unable to open file".
  if (depth == 0 && error->desc != nullptr) *static_cast<std::string*>(detail) = error->desc;
  return 0;
}

// Must run right after the failing call: every HDF5 API call starts by clearing the error stack.
std::string take_hdf5_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost_description, &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

std::string object_path_of(hid_t object) {
  const ssize_t length = H5Iget_name(object, nullptr, 0);
  if (length <= 0) return {};
  std::string name(static_cast<std::size_t>(length) + 1, '\0');
  H5Iget_name(object, name.data(), name.size());
  name.resize(static_cast<std::size_t>(length));
  return name;
}

[[noreturn]] void fail(hid_t context, std::string_view verb, std::string_view subject) {
  const std::string detail = take_hdf5_detail();
  std::string message(verb);
  if (!subject.empty()) message += " '" + std::string(subject) + "'";
  if (context >= 0) {
    const std::string file = file_name_of(context);
    if (!file.empty()) message += " in '" + file + "'";
  }
  if (!detail.empty()) message += " (HDF5: " + detail + ")";
  H5Eclear2(H5E_DEFAULT);
  throw RunError(message);
}

hid_t check_id(hid_t id, hid_t context, std::string_view verb, std::string_view subject) {
  if (id < 0) fail(context, verb, subject);
  return id;
}

void check(herr_t status, hid_t context, std::string_view verb, std::string_view subject) {
  if (status < 0) fail(context, verb, subject);
}

// Errors about a dataset name it by its path inside the file.
[[noreturn]] void fail_on(const Dataset& dataset, std::string_view verb) {
  const std::string detail = take_hdf5_detail();
  std::string message = std::string(verb) + " '" + object_path_of(dataset.id()) + "' in '" +
                        file_name_of(dataset.id()) + "'";
  if (!detail.empty()) message += " (HDF5: " + detail + ")";
  throw RunError(message);
}

void check_on(herr_t status, const Dataset& dataset, std::string_view verb) {
  if (status < 0) fail_on(dataset, verb);
}

// --- element types -------------------------------------------------------------------------------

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
struct Element<std::int32_t> {
  static hid_t in_memory() { return H5T_NATIVE_INT32; }
  static hid_t on_disk() { return H5T_STD_I32LE; }
};
template <>
struct Element<std::uint8_t> {
  static hid_t in_memory() { return H5T_NATIVE_UINT8; }
  static hid_t on_disk() { return H5T_STD_U8LE; }
};

hsize_t product(std::span<const hsize_t> dims) {
  return std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
}

// --- property lists ------------------------------------------------------------------------------

PropertyList file_access_properties() {
  PropertyList access(check_id(H5Pcreate(H5P_FILE_ACCESS), -1, "cannot create", "file access"));
  // The 1.8 object formats checksum their metadata, so damage is detected rather than misread,
  // and every HDF5 since 1.8 (h5py included) still reads the files.
  check(H5Pset_libver_bounds(access.id(), H5F_LIBVER_V18, H5F_LIBVER_LATEST), -1, "cannot set",
        "library version bounds");
#if H5_VERSION_GE(1, 10, 7)
  // Filesystems without flock (some network mounts) would otherwise refuse every open.
  check(H5Pset_file_locking(access.id(), true, true), -1, "cannot set", "file locking");
#endif
  return access;
}

PropertyList intermediate_group_creation() {
  PropertyList creation(check_id(H5Pcreate(H5P_LINK_CREATE), -1, "cannot create", "link list"));
  check(H5Pset_create_intermediate_group(creation.id(), 1), -1, "cannot set", "link creation");
  return creation;
}

// --- paths ---------------------------------------------------------------------------------------

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> components;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    const std::size_t end = std::min(path.find('/', begin), path.size());
    if (end > begin) components.emplace_back(path.substr(begin, end - begin));
    begin = end + 1;
  }
  return components;
}

H5I_type_t object_type_at(Location location, std::string_view path) {
  if (!exists(location, path)) return H5I_BADID;
  const std::string name(path);
  Object object(H5Oopen(location.id(), name.c_str(), H5P_DEFAULT));
  if (!object.valid()) {
    H5Eclear2(H5E_DEFAULT);  // a dangling soft link: nothing is there
    return H5I_BADID;
  }
  return H5Iget_type(object.id());
}

// Guards the recursive walks against hard-link cycles in foreign files (a stack overflow would be
// a crash on bad input).
constexpr int kMaximumGroupDepth = 64;

// Calls visit(path, group, dataset) for every group and dataset below `location`, depth first in
// name order; exactly one of the two pointers is non-null.
template <class Visit>
void walk_tree(Location location, const std::string& prefix, int depth, const Visit& visit) {
  if (depth > kMaximumGroupDepth) {
    fail(location.id(), "groups nested too deeply (a link cycle?) below", prefix);
  }
  for (const std::string& name : child_names(location)) {
    const std::string path = prefix.empty() ? name : prefix + "/" + name;
    const H5I_type_t type = object_type_at(location, name);
    if (type == H5I_GROUP) {
      Group group = open_group(location, name);
      visit(path, &group, nullptr);
      walk_tree(Location(group), path, depth + 1, visit);
    } else if (type == H5I_DATASET) {
      Dataset dataset = open_dataset(location, name);
      visit(path, nullptr, &dataset);
    }
  }
}

// --- attributes ----------------------------------------------------------------------------------

Attribute create_attribute(Node node, std::string_view name, hid_t type, hid_t space) {
  const std::string attribute_name(name);
  if (has_attribute(node, name)) {
    check(H5Adelete(node.id(), attribute_name.c_str()), node.id(), "cannot replace attribute",
          name);
  }
  return Attribute(
      check_id(H5Acreate2(node.id(), attribute_name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
               node.id(), "cannot create attribute", name));
}

Attribute open_attribute(Node node, std::string_view name) {
  const std::string attribute_name(name);
  if (!has_attribute(node, name)) {
    const std::string where = object_path_of(node.id());
    throw RunError("missing attribute '" + attribute_name + "' on '" + where + "' in '" +
                   file_name_of(node.id()) + "'");
  }
  return Attribute(check_id(H5Aopen(node.id(), attribute_name.c_str(), H5P_DEFAULT), node.id(),
                            "cannot open attribute", name));
}

hsize_t element_count_of(const Attribute& attribute, Node node, std::string_view name) {
  Dataspace space(
      check_id(H5Aget_space(attribute.id()), node.id(), "cannot inspect attribute", name));
  const hssize_t count = H5Sget_simple_extent_npoints(space.id());
  if (count < 0) fail(node.id(), "cannot inspect attribute", name);
  return static_cast<hsize_t>(count);
}

H5T_class_t class_of(const Attribute& attribute) {
  Datatype type(H5Aget_type(attribute.id()));
  return type.valid() ? H5Tget_class(type.id()) : H5T_NO_CLASS;
}

template <class T>
std::vector<T> read_numeric_attribute(Node node, std::string_view name) {
  Attribute attribute = open_attribute(node, name);
  const H5T_class_t type_class = class_of(attribute);
  if (type_class != H5T_INTEGER && type_class != H5T_FLOAT) {
    throw RunError("attribute '" + std::string(name) + "' on '" + object_path_of(node.id()) +
                   "' in '" + file_name_of(node.id()) + "' is not numeric");
  }
  std::vector<T> values(element_count_of(attribute, node, name));
  if (!values.empty()) {
    check(H5Aread(attribute.id(), Element<T>::in_memory(), values.data()), node.id(),
          "cannot read attribute", name);
  }
  return values;
}

template <class T>
T read_scalar_attribute(Node node, std::string_view name) {
  const std::vector<T> values = read_numeric_attribute<T>(node, name);
  if (values.size() != 1) {
    throw RunError("attribute '" + std::string(name) + "' on '" + object_path_of(node.id()) +
                   "' in '" + file_name_of(node.id()) + "' holds " + std::to_string(values.size()) +
                   " values where one was expected");
  }
  return values.front();
}

template <class T>
void write_numeric_attribute(Node node, std::string_view name, std::span<const T> values,
                             bool as_scalar) {
  const hsize_t count = values.size();
  Dataspace space(as_scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr));
  check_id(space.id(), node.id(), "cannot create dataspace for attribute", name);
  Attribute attribute = create_attribute(node, name, Element<T>::on_disk(), space.id());
  if (count > 0) {
    check(H5Awrite(attribute.id(), Element<T>::in_memory(), values.data()), node.id(),
          "cannot write attribute", name);
  }
}

Datatype fixed_string_type(std::size_t longest, bool ascii) {
  Datatype type(H5Tcopy(H5T_C_S1));
  // The size counts the terminating NUL, so even an empty string has a valid (non-zero) size.
  check(H5Tset_size(type.id(), longest + 1), -1, "cannot size", "string type");
  check(H5Tset_strpad(type.id(), H5T_STR_NULLTERM), -1, "cannot pad", "string type");
  check(H5Tset_cset(type.id(), ascii ? H5T_CSET_ASCII : H5T_CSET_UTF8), -1, "cannot set",
        "string character set");
  return type;
}

void write_string_attribute(Node node, std::string_view name,
                            std::span<const std::string_view> values, bool as_scalar) {
  std::size_t longest = 0;
  bool ascii = true;
  for (std::string_view value : values) {
    longest = std::max(longest, value.size());
    ascii = ascii && std::all_of(value.begin(), value.end(),
                                 [](char c) { return static_cast<unsigned char>(c) < 0x80; });
  }
  Datatype type = fixed_string_type(longest, ascii);
  const std::size_t stride = longest + 1;
  std::vector<char> buffer(stride * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::copy(values[i].begin(), values[i].end(), buffer.begin() + i * stride);
  }
  const hsize_t count = values.size();
  Dataspace space(as_scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr));
  check_id(space.id(), node.id(), "cannot create dataspace for attribute", name);
  Attribute attribute = create_attribute(node, name, type.id(), space.id());
  if (count > 0) {
    check(H5Awrite(attribute.id(), type.id(), buffer.data()), node.id(), "cannot write attribute",
          name);
  }
}

std::vector<std::string> read_strings(const Attribute& attribute, Node node,
                                      std::string_view name) {
  Datatype stored(
      check_id(H5Aget_type(attribute.id()), node.id(), "cannot inspect attribute", name));
  if (H5Tget_class(stored.id()) != H5T_STRING) {
    throw RunError("attribute '" + std::string(name) + "' on '" + object_path_of(node.id()) +
                   "' in '" + file_name_of(node.id()) + "' is not a string");
  }
  const hsize_t count = element_count_of(attribute, node, name);
  std::vector<std::string> values;
  values.reserve(count);
  if (count == 0) return values;
  if (H5Tis_variable_str(stored.id()) > 0) {
    Datatype memory(H5Tcopy(H5T_C_S1));
    check(H5Tset_size(memory.id(), H5T_VARIABLE), -1, "cannot size", "string type");
    // HDF5 converts no string between character sets: read in the stored one (h5py writes UTF-8).
    check(H5Tset_cset(memory.id(), H5Tget_cset(stored.id())), -1, "cannot set",
          "string character set");
    std::vector<char*> pointers(count, nullptr);
    check(H5Aread(attribute.id(), memory.id(), pointers.data()), node.id(), "cannot read attribute",
          name);
    for (char* pointer : pointers) values.emplace_back(pointer != nullptr ? pointer : "");
    Dataspace space(H5Aget_space(attribute.id()));
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(memory.id(), space.id(), H5P_DEFAULT, pointers.data());
#else
    H5Dvlen_reclaim(memory.id(), space.id(), H5P_DEFAULT, pointers.data());
#endif
    return values;
  }
  const std::size_t stride = H5Tget_size(stored.id());
  Datatype memory(H5Tcopy(stored.id()));
  std::vector<char> buffer(stride * count, '\0');
  check(H5Aread(attribute.id(), memory.id(), buffer.data()), node.id(), "cannot read attribute",
        name);
  const bool space_padded = H5Tget_strpad(stored.id()) == H5T_STR_SPACEPAD;
  for (hsize_t i = 0; i < count; ++i) {
    std::string_view text(buffer.data() + i * stride, stride);
    text = text.substr(0, std::min(text.find('\0'), text.size()));
    if (space_padded) text = text.substr(0, text.find_last_not_of(' ') + 1);
    values.emplace_back(text);
  }
  return values;
}

std::string shape_text(std::span<const hsize_t> shape) {
  std::string text = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ", ";
    text += std::to_string(shape[i]);
  }
  if (shape.size() == 1) text += ",";
  return text + ")";
}

}  // namespace

// --- files ---------------------------------------------------------------------------------------

void File::close() {
  if (!valid()) return;
  const hid_t id = release();
  if (H5Fclose(id) < 0) fail(-1, "cannot close HDF5 file", "");
}

void silence_error_printing() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

File create_file(const std::filesystem::path& path) {
  silence_error_printing();
  PropertyList access = file_access_properties();
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.id());
  if (id < 0) {
    const std::string detail = take_hdf5_detail();
    throw RunError("cannot create HDF5 file '" + path.string() + "'" +
                   (detail.empty() ? std::string() : " (HDF5: " + detail + ")"));
  }
  return File(id);
}

bool is_hdf5_file(const std::filesystem::path& path) noexcept {
  // The superblock signature sits at byte 0 or, after a user block, at 512, 1024, 2048, ...
  static constexpr std::array<char, 8> kSignature = {'\x89', 'H',  'D',    'F',
                                                     '\r',   '\n', '\x1a', '\n'};
  try {
    std::ifstream stream(path, std::ios::binary);
    if (!stream) return false;
    stream.seekg(0, std::ios::end);
    const std::streamoff size = stream.tellg();
    for (std::streamoff offset = 0; offset + 8 <= size; offset = offset == 0 ? 512 : offset * 2) {
      std::array<char, 8> bytes{};
      stream.seekg(offset);
      if (!stream.read(bytes.data(), bytes.size())) return false;
      if (bytes == kSignature) return true;
    }
  } catch (...) {
  }
  return false;
}

File open_file(const std::filesystem::path& path, Access access) {
  silence_error_printing();
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (!std::filesystem::exists(status)) {
    throw InputError("cannot open '" + path.string() + "': no such file");
  }
  if (std::filesystem::is_directory(status)) {
    throw InputError("cannot open '" + path.string() + "': it is a directory, not a file");
  }
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
      throw InputError("cannot read '" + path.string() + "': " + std::strerror(errno));
    }
  }
  if (!is_hdf5_file(path)) {
    throw InputError("'" + path.string() + "' is not an HDF5 file");
  }
  if (access == Access::kReadWrite && ::access(path.c_str(), W_OK) != 0) {
    throw InputError("cannot open '" + path.string() + "' for writing: " + std::strerror(errno));
  }
  PropertyList properties = file_access_properties();
  const unsigned flags = access == Access::kReadOnly ? H5F_ACC_RDONLY : H5F_ACC_RDWR;
  const hid_t id = H5Fopen(path.c_str(), flags, properties.id());
  if (id < 0) {
    const std::string detail = take_hdf5_detail();
    throw InputError("'" + path.string() + "' is truncated or damaged; HDF5 cannot open it" +
                     (detail.empty() ? std::string() : ": " + detail));
  }
  return File(id);
}

void flush(const File& file) {
  check(H5Fflush(file.id(), H5F_SCOPE_GLOBAL), file.id(), "cannot flush", "");
}

std::string file_name_of(hid_t object) {
  const ssize_t length = H5Fget_name(object, nullptr, 0);
  if (length <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return {};
  }
  std::string name(static_cast<std::size_t>(length) + 1, '\0');
  H5Fget_name(object, name.data(), name.size());
  name.resize(static_cast<std::size_t>(length));
  return name;
}

// --- groups and links ----------------------------------------------------------------------------

bool exists(Location location, std::string_view path) {
  // H5Lexists fails rather than answering false when a parent is missing, so walk the components.
  std::string prefix = path.starts_with('/') ? "/" : "";
  for (const std::string& component : split_path(path)) {
    if (!prefix.empty() && prefix.back() != '/') prefix += '/';
    prefix += component;
    const htri_t found = H5Lexists(location.id(), prefix.c_str(), H5P_DEFAULT);
    if (found <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  return true;
}

Group open_group(Location location, std::string_view path) {
  const std::string name(path.empty() ? "." : path);
  return Group(check_id(H5Gopen2(location.id(), name.c_str(), H5P_DEFAULT), location.id(),
                        "cannot open group", path));
}

Group require_group(Location location, std::string_view path) {
  if (exists(location, path)) return open_group(location, path);
  const std::string name(path);
  PropertyList creation = intermediate_group_creation();
  return Group(
      check_id(H5Gcreate2(location.id(), name.c_str(), creation.id(), H5P_DEFAULT, H5P_DEFAULT),
               location.id(), "cannot create group", path));
}

void remove_link(Location location, std::string_view path) {
  const std::string name(path);
  check(H5Ldelete(location.id(), name.c_str(), H5P_DEFAULT), location.id(), "cannot remove", path);
}

std::vector<std::string> child_names(Location location) {
  H5G_info_t info;
  check(H5Gget_info(location.id(), &info), location.id(), "cannot list group", "");
  std::vector<std::string> names;
  names.reserve(info.nlinks);
  for (hsize_t index = 0; index < info.nlinks; ++index) {
    const ssize_t length = H5Lget_name_by_idx(location.id(), ".", H5_INDEX_NAME, H5_ITER_INC, index,
                                              nullptr, 0, H5P_DEFAULT);
    if (length < 0) fail(location.id(), "cannot list group", "");
    std::string name(static_cast<std::size_t>(length) + 1, '\0');
    H5Lget_name_by_idx(location.id(), ".", H5_INDEX_NAME, H5_ITER_INC, index, name.data(),
                       name.size(), H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(length));
    names.push_back(std::move(name));
  }
  return names;
}

bool is_dataset(Location location, std::string_view path) {
  return object_type_at(location, path) == H5I_DATASET;
}

bool is_group(Location location, std::string_view path) {
  return object_type_at(location, path) == H5I_GROUP;
}

bool is_plain_relative_path(std::string_view path) {
  if (path.empty() || path.starts_with('/') || path.ends_with('/')) return false;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    const std::size_t end = std::min(path.find('/', begin), path.size());
    const std::string_view component = path.substr(begin, end - begin);
    if (component.empty() || component == "." || component == "..") return false;
    begin = end + 1;
  }
  return true;
}

std::vector<std::string> dataset_paths_below(Location location) {
  std::vector<std::string> paths;
  walk_tree(location, "", 0,
            [&paths](const std::string& path, const Group*, const Dataset* dataset) {
              if (dataset != nullptr) paths.push_back(path);
            });
  return paths;
}

// --- datasets ------------------------------------------------------------------------------------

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
  constexpr hsize_t kTargetChunkBytes = 32 * 1024;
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
SHEARCELL_INSTANTIATE_DATASET_FUNCTIONS(std::int32_t)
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

// --- attributes ----------------------------------------------------------------------------------

bool has_attribute(Node node, std::string_view name) {
  const std::string attribute_name(name);
  const htri_t found = H5Aexists(node.id(), attribute_name.c_str());
  if (found < 0) fail(node.id(), "cannot look up attribute", name);
  return found > 0;
}

std::vector<std::string> attribute_names(Node node) {
  std::vector<std::string> names;
  hsize_t position = 0;
  const auto collect = [](hid_t, const char* name, const H5A_info_t*, void* into) -> herr_t {
    static_cast<std::vector<std::string>*>(into)->emplace_back(name);
    return 0;
  };
  check(H5Aiterate2(node.id(), H5_INDEX_NAME, H5_ITER_INC, &position, collect, &names), node.id(),
        "cannot list attributes of", object_path_of(node.id()));
  return names;
}

void write_attribute(Node node, std::string_view name, double value) {
  write_numeric_attribute<double>(node, name, std::span(&value, 1), true);
}
void write_attribute(Node node, std::string_view name, std::int64_t value) {
  write_numeric_attribute<std::int64_t>(node, name, std::span(&value, 1), true);
}
void write_attribute(Node node, std::string_view name, std::string_view value) {
  write_string_attribute(node, name, std::span(&value, 1), true);
}
void write_attribute(Node node, std::string_view name, std::span<const double> values) {
  write_numeric_attribute<double>(node, name, values, false);
}
void write_attribute(Node node, std::string_view name, std::span<const std::int64_t> values) {
  write_numeric_attribute<std::int64_t>(node, name, values, false);
}
void write_attribute(Node node, std::string_view name, std::span<const std::string> values) {
  const std::vector<std::string_view> views(values.begin(), values.end());
  write_string_attribute(node, name, views, false);
}

void write_variable_length_attribute(Node node, std::string_view name, std::string_view value) {
  Datatype type(H5Tcopy(H5T_C_S1));
  check(H5Tset_size(type.id(), H5T_VARIABLE), -1, "cannot size", "string type");
  check(H5Tset_cset(type.id(), H5T_CSET_UTF8), -1, "cannot set", "string character set");
  Dataspace space(H5Screate(H5S_SCALAR));
  check_id(space.id(), node.id(), "cannot create dataspace for attribute", name);
  Attribute attribute = create_attribute(node, name, type.id(), space.id());
  const std::string text(value);
  const char* pointer = text.c_str();
  check(H5Awrite(attribute.id(), type.id(), &pointer), node.id(), "cannot write attribute", name);
}

double read_double_attribute(Node node, std::string_view name) {
  return read_scalar_attribute<double>(node, name);
}
std::int64_t read_int64_attribute(Node node, std::string_view name) {
  return read_scalar_attribute<std::int64_t>(node, name);
}
std::vector<double> read_double_array_attribute(Node node, std::string_view name) {
  return read_numeric_attribute<double>(node, name);
}
std::vector<std::int64_t> read_int64_array_attribute(Node node, std::string_view name) {
  return read_numeric_attribute<std::int64_t>(node, name);
}
std::vector<std::string> read_string_array_attribute(Node node, std::string_view name) {
  Attribute attribute = open_attribute(node, name);
  return read_strings(attribute, node, name);
}
std::string read_string_attribute(Node node, std::string_view name) {
  const std::vector<std::string> values = read_string_array_attribute(node, name);
  if (values.size() != 1) {
    throw RunError("attribute '" + std::string(name) + "' on '" + object_path_of(node.id()) +
                   "' in '" + file_name_of(node.id()) + "' holds " + std::to_string(values.size()) +
                   " strings where one was expected");
  }
  return values.front();
}

std::string attribute_as_text(Node node, std::string_view name) {
  Attribute attribute = open_attribute(node, name);
  Dataspace space(H5Aget_space(attribute.id()));
  const bool is_array = space.valid() && H5Sget_simple_extent_ndims(space.id()) > 0;
  std::vector<std::string> items;
  switch (class_of(attribute)) {
    case H5T_FLOAT:
      for (double value : read_numeric_attribute<double>(node, name)) {
        items.push_back(shortest_text(value));
      }
      break;
    case H5T_INTEGER:
      for (std::int64_t value : read_numeric_attribute<std::int64_t>(node, name)) {
        items.push_back(std::to_string(value));
      }
      break;
    case H5T_STRING:
      for (const std::string& value : read_strings(attribute, node, name)) {
        items.push_back("\"" + value + "\"");
      }
      break;
    default:
      return "(unsupported type)";
  }
  std::string text;
  for (std::size_t i = 0; i < items.size(); ++i) text += (i > 0 ? ", " : "") + items[i];
  return is_array ? "[" + text + "]" : text;
}

// --- description ---------------------------------------------------------------------------------

std::string describe(const File& file) {
  std::ostringstream out;
  const auto describe_attributes = [&out](Node node) {
    for (const std::string& name : attribute_names(node)) {
      out << "    @" << name << " = " << attribute_as_text(node, name) << "\n";
    }
  };
  out << "/  group\n";
  describe_attributes(Node(file));
  walk_tree(Location(file), "", 0,
            [&](const std::string& path, const Group* group, const Dataset* dataset) {
              if (group != nullptr) {
                out << "/" << path << "  group\n";
                describe_attributes(Node(*group));
              } else {
                out << "/" << path << "  dataset " << type_description(*dataset) << " "
                    << shape_text(shape_of(*dataset)) << "\n";
                describe_attributes(Node(*dataset));
              }
            });
  return out.str();
}

}  // namespace shearcell::h5
