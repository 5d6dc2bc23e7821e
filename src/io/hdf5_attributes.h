#pragma once
// Attributes: numbers, strings and short arrays of them, attached to a file's root, a group or a
// dataset.
#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "src/io/hdf5_handles.h"

namespace shearcell::h5 {

// Writing replaces an attribute of the same name. Strings are stored as fixed-length,
// NUL-terminated ASCII/UTF-8; reading also accepts variable-length strings written by other tools.

bool has_attribute(Node node, std::string_view name);
std::vector<std::string> attribute_names(Node node);

void write_attribute(Node node, std::string_view name, double value);
void write_attribute(Node node, std::string_view name, std::int64_t value);
void write_attribute(Node node, std::string_view name, std::string_view value);
void write_attribute(Node node, std::string_view name, std::span<const std::int64_t> values);
void write_attribute(Node node, std::string_view name, std::span<const std::string> values);
/// A scalar variable-length UTF-8 string: what h5py writes for a Python str and hands back as
/// one (it returns fixed-length strings as bytes), for readers that compare attributes to str.
void write_variable_length_attribute(Node node, std::string_view name, std::string_view value);

// Scalar readers also accept a one-element array; all throw RunError when missing or mistyped.
std::int64_t read_int64_attribute(Node node, std::string_view name);
std::string read_string_attribute(Node node, std::string_view name);
std::vector<std::int64_t> read_int64_array_attribute(Node node, std::string_view name);

/// An attribute's value rendered for humans: numbers, [arrays] or "strings".
std::string attribute_as_text(Node node, std::string_view name);

}  // namespace shearcell::h5
