#include "src/io/hdf5_files.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "src/core/errors.h"
#include "src/io/hdf5_attributes.h"
#include "src/io/hdf5_datasets.h"
#include "src/io/hdf5_errors.h"

namespace shearcell::h5 {

using detail::check;
using detail::check_id;
using detail::fail;
using detail::intermediate_group_creation;
using detail::shape_text;
using detail::take_hdf5_detail;

namespace {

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

/// Names of the links directly inside a group, in name order.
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
    std::string path = prefix;
    if (!path.empty()) path += '/';
    path += name;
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

}  // namespace

PropertyList detail::intermediate_group_creation() {
  PropertyList creation(check_id(H5Pcreate(H5P_LINK_CREATE), -1, "cannot create", "link list"));
  check(H5Pset_create_intermediate_group(creation.id(), 1), -1, "cannot set", "link creation");
  return creation;
}

// --- files ---------------------------------------------------------------------------------------

void File::close() {
  if (!valid()) return;
  const hid_t id = release();
  if (H5Fclose(id) < 0) fail(-1, "cannot close HDF5 file", "");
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
