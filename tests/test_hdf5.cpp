// The RAII layer over HDF5: handles close, datasets grow and shrink, attributes round-trip, and
// failures become exceptions that name the file instead of HDF5 error dumps on stderr.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io_test_directory.h"
#include "src/core/errors.h"
#include "src/io/hdf5.h"

namespace shearcell::h5 {
namespace {

using Hdf5Test = testing::IoTestDirectory;

TEST_F(Hdf5Test, HandlesCloseWhenTheyGoOutOfScope) {
  {
    File file = create_file(temp_path("handles.h5"));
    Group group = require_group(file, "a/b/c");
    const std::array<hsize_t, 1> row = {3};
    Dataset dataset = create_extendable_dataset<double>(group, "series", row);
    write_attribute(dataset, "unit", std::string_view("d"));
    EXPECT_GT(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
  }
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

TEST_F(Hdf5Test, MovingTransfersOwnershipAndAssignmentClosesTheOldHandle) {
  File file = create_file(temp_path("move.h5"));
  Group first = require_group(file, "first");
  const hid_t first_id = first.id();
  Group moved = std::move(first);
  EXPECT_FALSE(first.valid());  // NOLINT(bugprone-use-after-move): the point of the test
  EXPECT_EQ(moved.id(), first_id);
  moved = require_group(file, "second");
  EXPECT_LE(H5Iis_valid(first_id), 0);  // the first group was closed by the assignment
  moved.reset();
  file.close();
  EXPECT_FALSE(file.valid());
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

TEST_F(Hdf5Test, ExtendableDatasetsAppendTruncateAndReopen) {
  const std::filesystem::path path = temp_path("series.h5");
  {
    File file = create_file(path);
    const std::array<hsize_t, 2> matrix = {2, 2};
    Dataset tensors = create_extendable_dataset<double>(file, "tensors", matrix);
    Dataset steps = create_extendable_dataset<std::int64_t>(file, "steps", {});
    Dataset counts = create_extendable_dataset<std::uint8_t>(file, "counts", {}, 2);
    for (int row = 0; row < 5; ++row) {
      const std::array<double, 4> tensor = {row + 0.5, row + 0.25, -row * 1.0, 1e-300 * row};
      append_rows<double>(tensors, tensor);
      const std::int64_t step = std::int64_t{1} << (30 + row);
      append_rows<std::int64_t>(steps, std::span(&step, 1));
      const auto count = static_cast<std::uint8_t>(250 + row);
      append_rows<std::uint8_t>(counts, std::span(&count, 1));
    }
    EXPECT_EQ(shape_of(tensors), (std::vector<hsize_t>{5, 2, 2}));
    resize_rows(tensors, 3);
    resize_rows(steps, 3);
    EXPECT_EQ(row_count(tensors), 3u);
    // Appending after a truncation continues right after the kept rows.
    const std::array<double, 4> replacement = {9, 9, 9, 9};
    append_rows<double>(tensors, replacement);
    EXPECT_THROW(append_rows<double>(tensors, std::span(replacement).first(3)), RunError);
  }
  File file = open_file(path, Access::kReadOnly);
  const std::vector<double> tensors = read_all<double>(open_dataset(file, "tensors"));
  ASSERT_EQ(tensors.size(), 16u);
  EXPECT_EQ(tensors[4 * 2 + 0], 2.5);
  EXPECT_EQ(tensors[4 * 2 + 3], 2e-300);
  EXPECT_EQ(tensors[4 * 3 + 0], 9.0);
  EXPECT_EQ(read_all<std::int64_t>(open_dataset(file, "steps")),
            (std::vector<std::int64_t>{1LL << 30, 1LL << 31, 1LL << 32}));
  EXPECT_EQ(read_all<std::uint8_t>(open_dataset(file, "counts")),
            (std::vector<std::uint8_t>{250, 251, 252, 253, 254}));
  EXPECT_EQ(read_rows<double>(open_dataset(file, "tensors"), 1, 1),
            (std::vector<double>{1.5, 1.25, -1.0, 1e-300}));
  EXPECT_THROW(read_rows<double>(open_dataset(file, "tensors"), 3, 2), RunError);
  EXPECT_EQ(type_description(open_dataset(file, "steps")), "int64");
  EXPECT_EQ(type_description(open_dataset(file, "counts")), "uint8");
}

TEST_F(Hdf5Test, FixedDatasetsIncludingEmptyAndScalar) {
  File file = create_file(temp_path("fixed.h5"));
  const std::vector<double> values = {1, 2, 3, 4, 5, 6};
  const std::array<hsize_t, 2> shape = {2, 3};
  write_dataset<double>(file, "deep/inside/matrix", values, shape);
  const std::array<hsize_t, 1> empty_shape = {0};
  write_dataset<std::int64_t>(file, "empty", {}, empty_shape);
  const double scalar = 42.0;
  write_dataset<double>(file, "scalar", std::span(&scalar, 1), {});
  EXPECT_THROW(write_dataset<double>(file, "wrong", values, empty_shape), RunError);
  EXPECT_EQ(read_all<double>(open_dataset(file, "deep/inside/matrix")), values);
  EXPECT_EQ(shape_of(open_dataset(file, "deep/inside/matrix")), (std::vector<hsize_t>{2, 3}));
  EXPECT_TRUE(read_all<std::int64_t>(open_dataset(file, "empty")).empty());
  EXPECT_EQ(read_all<double>(open_dataset(file, "scalar")), std::vector<double>{42.0});
  EXPECT_EQ(dataset_paths_below(file),
            (std::vector<std::string>{"deep/inside/matrix", "empty", "scalar"}));
}

TEST_F(Hdf5Test, AttributesRoundTripAndReplace) {
  File file = create_file(temp_path("attributes.h5"));
  Group group = require_group(file, "g");
  write_attribute(group, "real", 0.1);
  write_attribute(group, "integer", std::int64_t{-7});
  write_attribute(group, "text", std::string_view("periodic"));
  write_attribute(group, "empty", std::string_view(""));
  write_attribute(group, "utf8", std::string_view("\xce\xb3-dot"));
  const std::array<std::int64_t, 2> version = {1, 1};
  write_attribute(group, "version", std::span<const std::int64_t>(version));
  const std::array<std::string, 2> boundary = {"periodic", "none"};
  write_attribute(group, "boundary", std::span<const std::string>(boundary));
  write_attribute(group, "real", 0.2);  // replaces, does not fail

  EXPECT_EQ(attribute_as_text(group, "real"), "0.2");
  EXPECT_EQ(read_int64_attribute(group, "integer"), -7);
  EXPECT_EQ(read_string_attribute(group, "text"), "periodic");
  EXPECT_EQ(read_string_attribute(group, "empty"), "");
  EXPECT_EQ(read_string_attribute(group, "utf8"), "\xce\xb3-dot");
  EXPECT_EQ(read_int64_array_attribute(group, "version"), (std::vector<std::int64_t>{1, 1}));
  EXPECT_EQ(attribute_as_text(group, "boundary"), "[\"periodic\", \"none\"]");
  EXPECT_EQ(attribute_as_text(group, "version"), "[1, 1]");
  EXPECT_EQ(attribute_as_text(group, "text"), "\"periodic\"");
  EXPECT_EQ(attribute_names(group).size(), 7u);
  EXPECT_THROW(read_int64_attribute(group, "missing"), RunError);
  EXPECT_THROW(read_int64_attribute(group, "text"), RunError);
  EXPECT_THROW(read_int64_attribute(group, "version"), RunError);  // two values, not one
  EXPECT_THROW(read_string_attribute(group, "boundary"), RunError);
}

TEST_F(Hdf5Test, ReadsVariableLengthStringsWrittenByOtherTools) {
  File file = create_file(temp_path("vlen.h5"));
  // Written with the bare C API the way h5py writes str attributes.
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attribute = H5Acreate2(file.id(), "name", type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = "someone else";
  H5Awrite(attribute, type, &text);
  H5Aclose(attribute);
  H5Sclose(space);
  H5Tclose(type);
  EXPECT_EQ(read_string_attribute(file, "name"), "someone else");
}

TEST_F(Hdf5Test, PathsAndLinks) {
  File file = create_file(temp_path("paths.h5"));
  require_group(file, "x/y");
  EXPECT_TRUE(exists(file, "x"));
  EXPECT_TRUE(exists(file, "x/y"));
  EXPECT_TRUE(exists(file, "/x/y"));
  EXPECT_FALSE(exists(file, "x/z/w"));  // a missing parent answers false, not an error
  EXPECT_TRUE(is_group(file, "x/y"));
  EXPECT_FALSE(is_dataset(file, "x/y"));
  EXPECT_EQ(describe(file), "/  group\n/x  group\n/x/y  group\n");
  remove_link(file, "x/y");
  EXPECT_FALSE(exists(file, "x/y"));
  EXPECT_TRUE(is_plain_relative_path("a/b"));
  EXPECT_FALSE(is_plain_relative_path(""));
  EXPECT_FALSE(is_plain_relative_path("/a"));
  EXPECT_FALSE(is_plain_relative_path("a//b"));
  EXPECT_FALSE(is_plain_relative_path("a/../b"));
  EXPECT_FALSE(is_plain_relative_path("a/"));
}

TEST_F(Hdf5Test, FailuresBecomeExceptionsNamingTheFileAndPrintNothing) {
  const std::filesystem::path path = temp_path("errors.h5");
  ::testing::internal::CaptureStderr();
  {
    File file = create_file(path);
    write_dataset<double>(file, "taken", std::vector<double>{1.0}, std::array<hsize_t, 1>{1});
    try {
      write_dataset<double>(file, "taken", std::vector<double>{1.0}, std::array<hsize_t, 1>{1});
      ADD_FAILURE() << "creating a dataset twice must fail";
    } catch (const RunError& error) {
      EXPECT_NE(std::string(error.what()).find("errors.h5"), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("taken"), std::string::npos) << error.what();
    }
    EXPECT_THROW(open_group(file, "nowhere"), RunError);
    EXPECT_THROW(open_dataset(file, "nowhere"), RunError);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST_F(Hdf5Test, OpeningUserFilesReportsInputErrors) {
  const std::filesystem::path text = temp_path("notes.txt");
  std::ofstream(text) << "not hdf5 at all\n";
  ::testing::internal::CaptureStderr();
  try {
    open_file(temp_path("missing.h5"), Access::kReadOnly);
    ADD_FAILURE();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("no such file"), std::string::npos) << error.what();
  }
  try {
    open_file(text, Access::kReadOnly);
    ADD_FAILURE();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("not an HDF5 file"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(open_file(directory_, Access::kReadOnly), InputError);
  EXPECT_FALSE(is_hdf5_file(text));
  EXPECT_FALSE(is_hdf5_file(temp_path("missing.h5")));
  EXPECT_THROW(create_file(temp_path("no/such/directory/x.h5")), RunError);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST_F(Hdf5Test, DescribeListsGroupsDatasetsAndAttributes) {
  const std::filesystem::path path = temp_path("describe.h5");
  {
    File file = create_file(path);
    Group group = require_group(file, "particles");
    write_attribute(group, "dimension", std::int64_t{2});
    const std::array<hsize_t, 1> row = {2};
    Dataset dataset = create_extendable_dataset<double>(group, "position", row);
    append_rows<double>(dataset, std::vector<double>{1, 2, 3, 4});
  }
  const std::string description = describe(open_file(path, Access::kReadOnly));
  EXPECT_NE(description.find("/particles  group"), std::string::npos) << description;
  EXPECT_NE(description.find("@dimension = 2"), std::string::npos) << description;
  EXPECT_NE(description.find("/particles/position  dataset float64 (2, 2)"), std::string::npos)
      << description;
}

}  // namespace
}  // namespace shearcell::h5
