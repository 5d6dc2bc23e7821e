#include "src/io/hdf5_attributes.h"

#include <algorithm>

#include "src/core/errors.h"
#include "src/core/shortest_text.h"
#include "src/io/hdf5_datasets.h"
#include "src/io/hdf5_errors.h"

namespace shearcell::h5 {

using detail::check;
using detail::check_id;
using detail::Element;
using detail::fail;
using detail::file_name_of;
using detail::object_path_of;

namespace {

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

std::vector<std::string> read_string_array(Node node, std::string_view name) {
  Attribute attribute = open_attribute(node, name);
  return read_strings(attribute, node, name);
}

}  // namespace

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

std::int64_t read_int64_attribute(Node node, std::string_view name) {
  return read_scalar_attribute<std::int64_t>(node, name);
}
std::vector<std::int64_t> read_int64_array_attribute(Node node, std::string_view name) {
  return read_numeric_attribute<std::int64_t>(node, name);
}
std::string read_string_attribute(Node node, std::string_view name) {
  const std::vector<std::string> values = read_string_array(node, name);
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

}  // namespace shearcell::h5
