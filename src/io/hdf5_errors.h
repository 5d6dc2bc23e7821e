#pragma once
// How the HDF5 layer reports failure. Every HDF5 failure becomes a C++ exception whose message
// names the file and the object: RunError by default (an I/O failure while running); open_file()
// and the readers built on it throw InputError, because the file they open was supplied by the
// user. HDF5's own error printing is switched off, so nothing reaches stderr except the one
// message the command line prints. The helpers in `detail` are for the layer's own files.
#include <hdf5.h>

#include <string>
#include <string_view>

#include "src/io/hdf5_handles.h"

namespace shearcell::h5 {

/// Switches off HDF5's automatic error printing for the calling thread (the library keeps that
/// setting per thread). Every function of the layer calls it, so callers need not.
void silence_error_printing();

namespace detail {

/// The innermost description on HDF5's error stack, which it then clears. Must run right after
/// the failing call: every HDF5 API call starts by clearing the stack.
std::string take_hdf5_detail();
/// The path of an object inside its file, and the name of the file that holds it ("" if none).
std::string object_path_of(hid_t object);
std::string file_name_of(hid_t object);

/// Throws RunError: "<verb> '<subject>' in '<file of context>' (HDF5: <detail>)".
[[noreturn]] void fail(hid_t context, std::string_view verb, std::string_view subject);
/// `id`, or fail() when it is negative.
hid_t check_id(hid_t id, hid_t context, std::string_view verb, std::string_view subject);
/// fail() when `status` is negative.
void check(herr_t status, hid_t context, std::string_view verb, std::string_view subject);
/// As fail() and check(), naming the dataset by its path inside the file.
[[noreturn]] void fail_on(const Dataset& dataset, std::string_view verb);
void check_on(herr_t status, const Dataset& dataset, std::string_view verb);

}  // namespace detail
}  // namespace shearcell::h5
