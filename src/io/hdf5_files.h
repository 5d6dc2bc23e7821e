#pragma once
// Files, groups and links: creating and opening files (a user-supplied file is checked before
// HDF5 sees it, so a bad one gets a clear InputError), the paths inside them, and a description
// of a whole file for `shearcell info`.
#include <hdf5.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "src/io/hdf5_handles.h"

namespace shearcell::h5 {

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
/// True when the object at `path` is a dataset (false for groups or when missing).
bool is_dataset(Location location, std::string_view path);
/// True when the object at `path` is a group (false for datasets or when missing).
bool is_group(Location location, std::string_view path);
/// True for a path of non-empty components joined by single '/', none of them "." or "..": a name
/// that stays inside the group it is created in.
bool is_plain_relative_path(std::string_view path);
/// Slash-separated paths, relative to `location`, of every dataset below it, in name order.
std::vector<std::string> dataset_paths_below(Location location);

// --- description ---------------------------------------------------------------------------------

/// Every group and dataset of the file (shapes and types) with their attributes, one per line,
/// for `shearcell info`. Throws RunError.
std::string describe(const File& file);

namespace detail {
/// Link creation properties that create missing parent groups.
PropertyList intermediate_group_creation();
}  // namespace detail

}  // namespace shearcell::h5
