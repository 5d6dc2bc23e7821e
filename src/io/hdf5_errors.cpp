#include "src/io/hdf5_errors.h"

#include "src/core/errors.h"

namespace shearcell::h5 {
namespace detail {
namespace {

herr_t keep_innermost_description(unsigned depth, const H5E_error2_t* error, void* detail) {
  // Walking upward, depth 0 is where the library detected the problem: the most specific text
  // ("truncated file: eof = ...") rather than the API's generic "unable to open file".
  if (depth == 0 && error->desc != nullptr) *static_cast<std::string*>(detail) = error->desc;
  return 0;
}

}  // namespace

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

}  // namespace detail

void silence_error_printing() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

}  // namespace shearcell::h5
