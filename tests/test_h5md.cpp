// run.h5: the H5MD 1.1 layout (checked with the bare C API, as a foreign reader would see it),
// frames in id order, observables, analysis rewrites, and a resume that reproduces an
// uninterrupted run's datasets bit for bit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io_test_directory.h"
#include "src/core/errors.h"
#include "src/io/h5md_writer.h"

namespace shearcell::io {
namespace {

constexpr std::int64_t kGrains = 5;

using H5mdTest = testing::IoTestDirectory;

std::vector<double> diameters() {
  return {1.0, 0.9, 1.1, 0.8, 1.2};
}

// Deterministic frame content: grain i at frame k has distinct, exactly representable values.
struct FrameData {
  double edges[2][2];
  std::vector<double> x, y, vx, vy, omega;
};

FrameData frame_data(int k) {
  FrameData frame{{{10.0, 0.0}, {0.125 * k, 10.0 + k}}, {}, {}, {}, {}, {}};
  for (int i = 0; i < kGrains; ++i) {
    frame.x.push_back(100.0 * k + i);
    frame.y.push_back(-100.0 * k - i);
    frame.vx.push_back(0.5 * i + k);
    frame.vy.push_back(0.25 * i - k);
    frame.omega.push_back(1e-3 * i * (k + 1));
  }
  return frame;
}

void append_frame(H5mdWriter& writer, int k) {
  const FrameData frame = frame_data(k);
  writer.append_frame(10 * k, 0.5 * k, frame.edges, frame.x, frame.y, frame.vx, frame.vy,
                      frame.omega);
}

// Row k of a run: one frame, a scalar observable, a 2x2 tensor, and (from row 8 on) an observable
// that starts late.
void append_row(H5mdWriter& writer, int k) {
  append_frame(writer, k);
  const double strain = 0.01 * k;
  writer.append_observable("strain", 10 * k, 0.5 * k, std::span(&strain, 1));
  const std::array<double, 4> stress = {1.0 + k, 0.3, 0.3, 1.0 - k};
  writer.append_observable("stress", 10 * k, 0.5 * k, stress);
  if (k >= 8) {
    const double late = k;
    writer.append_observable("late", 10 * k, 0.5 * k, std::span(&late, 1));
  }
}

H5mdWriter create_run(const std::filesystem::path& path) {
  H5mdWriter writer = H5mdWriter::create(path, kGrains, diameters(), "0.1.0-test");
  writer.declare_observable("stress", {2, 2});
  return writer;
}

std::string string_attribute(hid_t object, const char* name, std::size_t index = 0) {
  const hid_t attribute = H5Aopen(object, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(attribute);
  const hid_t space = H5Aget_space(attribute);
  const std::size_t size = H5Tget_size(type);
  const auto count = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  std::vector<char> buffer(size * count + 1, '\0');
  H5Aread(attribute, type, buffer.data());
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(attribute);
  return std::string(buffer.data() + index * size);
}

std::vector<hsize_t> dataset_shape(hid_t file, const char* path) {
  const hid_t dataset = H5Dopen2(file, path, H5P_DEFAULT);
  if (dataset < 0) return {};
  const hid_t space = H5Dget_space(dataset);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  H5Dclose(dataset);
  return dims;
}

TEST_F(H5mdTest, LayoutFollowsH5md11) {
  const std::filesystem::path path = temp_path("run.h5");
  {
    H5mdWriter writer = create_run(path);
    for (int k = 0; k < 3; ++k) append_row(writer, k);
    writer.close();
  }
  h5::silence_error_printing();
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);

  const hid_t h5md = H5Gopen2(file, "h5md", H5P_DEFAULT);
  ASSERT_GE(h5md, 0);
  int version[2] = {0, 0};
  const hid_t version_attribute = H5Aopen(h5md, "version", H5P_DEFAULT);
  H5Aread(version_attribute, H5T_NATIVE_INT, version);
  H5Aclose(version_attribute);
  EXPECT_EQ(version[0], 1);
  EXPECT_EQ(version[1], 1);
  H5Gclose(h5md);
  const hid_t author = H5Gopen2(file, "h5md/author", H5P_DEFAULT);
  EXPECT_EQ(string_attribute(author, "name"), "shearcell");
  H5Gclose(author);
  const hid_t creator = H5Gopen2(file, "h5md/creator", H5P_DEFAULT);
  EXPECT_EQ(string_attribute(creator, "name"), "shearcell");
  EXPECT_EQ(string_attribute(creator, "version"), "0.1.0-test");
  H5Gclose(creator);

  const hid_t box = H5Gopen2(file, "particles/grains/box", H5P_DEFAULT);
  ASSERT_GE(box, 0);
  int dimension = 0;
  const hid_t dimension_attribute = H5Aopen(box, "dimension", H5P_DEFAULT);
  H5Aread(dimension_attribute, H5T_NATIVE_INT, &dimension);
  H5Aclose(dimension_attribute);
  EXPECT_EQ(dimension, 2);
  EXPECT_EQ(string_attribute(box, "boundary", 0), "periodic");
  EXPECT_EQ(string_attribute(box, "boundary", 1), "periodic");
  H5Gclose(box);

  EXPECT_EQ(dataset_shape(file, "particles/grains/box/edges/value"),
            (std::vector<hsize_t>{3, 2, 2}));
  for (const char* series : {"position", "velocity"}) {
    const std::string value = std::string("particles/grains/") + series + "/value";
    EXPECT_EQ(dataset_shape(file, value.c_str()), (std::vector<hsize_t>{3, kGrains, 2}));
  }
  EXPECT_EQ(dataset_shape(file, "particles/grains/angular_velocity/value"),
            (std::vector<hsize_t>{3, kGrains}));
  for (const char* series : {"box/edges", "position", "velocity", "angular_velocity"}) {
    for (const char* part : {"step", "time"}) {
      const std::string name = std::string("particles/grains/") + series + "/" + part;
      EXPECT_EQ(dataset_shape(file, name.c_str()), (std::vector<hsize_t>{3})) << name;
    }
  }
  const hid_t step = H5Dopen2(file, "particles/grains/position/step", H5P_DEFAULT);
  const hid_t step_type = H5Dget_type(step);
  EXPECT_GT(H5Tequal(step_type, H5T_STD_I64LE), 0);
  H5Tclose(step_type);
  H5Dclose(step);
  EXPECT_EQ(dataset_shape(file, "particles/grains/diameter"), (std::vector<hsize_t>{kGrains}));
  std::vector<long long> ids(kGrains, -1);
  const hid_t id = H5Dopen2(file, "particles/grains/id", H5P_DEFAULT);
  H5Dread(id, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids.data());
  H5Dclose(id);
  EXPECT_EQ(ids, (std::vector<long long>{0, 1, 2, 3, 4}));

  EXPECT_EQ(dataset_shape(file, "observables/strain/value"), (std::vector<hsize_t>{3}));
  EXPECT_EQ(dataset_shape(file, "observables/stress/value"), (std::vector<hsize_t>{3, 2, 2}));
  EXPECT_EQ(dataset_shape(file, "observables/stress/step"), (std::vector<hsize_t>{3}));
  H5Fclose(file);
}

TEST_F(H5mdTest, FramesReadBackInIdOrder) {
  const std::filesystem::path path = temp_path("run.h5");
  {
    H5mdWriter writer = create_run(path);
    for (int k = 0; k < 4; ++k) append_row(writer, k);
  }
  const H5mdReader reader(path);
  EXPECT_EQ(reader.grain_count(), kGrains);
  EXPECT_EQ(reader.frame_count(), 4);
  EXPECT_EQ(reader.creator_version(), "0.1.0-test");
  EXPECT_EQ(reader.diameters(), diameters());
  EXPECT_EQ(reader.ids(), (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
  for (int k = 0; k < 4; ++k) {
    const H5mdFrame frame = reader.read_frame(k);
    const FrameData expected = frame_data(k);
    EXPECT_EQ(frame.step, 10 * k);
    EXPECT_EQ(frame.time, 0.5 * k);
    EXPECT_EQ(frame.edges[0][0], expected.edges[0][0]);
    EXPECT_EQ(frame.edges[0][1], 0.0);
    EXPECT_EQ(frame.edges[1][0], expected.edges[1][0]);
    EXPECT_EQ(frame.edges[1][1], expected.edges[1][1]);
    EXPECT_EQ(frame.x, expected.x);
    EXPECT_EQ(frame.y, expected.y);
    EXPECT_EQ(frame.vx, expected.vx);
    EXPECT_EQ(frame.vy, expected.vy);
    EXPECT_EQ(frame.omega, expected.omega);
  }
  EXPECT_THROW(reader.read_frame(4), InputError);
  EXPECT_THROW(reader.read_frame(-1), InputError);
}

TEST_F(H5mdTest, ObservablesOfScalarAndTensorShapes) {
  const std::filesystem::path path = temp_path("run.h5");
  {
    H5mdWriter writer = create_run(path);
    for (int k = 0; k < 3; ++k) append_row(writer, k);
    const std::array<double, 3> wrong = {1, 2, 3};
    EXPECT_THROW(writer.append_observable("stress", 99, 9.9, wrong), RunError);
    EXPECT_THROW(writer.declare_observable("stress", {4}), RunError);
    writer.declare_observable("stress", {2, 2});  // same shape again: fine
    EXPECT_THROW(writer.declare_observable("../escape", {}), RunError);
    const std::array<double, 3> triple = {1, 2, 3};
    writer.append_observable("nested/triple", 0, 0.0, triple);
  }
  const H5mdReader reader(path);
  EXPECT_EQ(reader.observable_names(),
            (std::vector<std::string>{"nested/triple", "strain", "stress"}));
  const H5mdObservable strain = reader.read_observable("strain");
  EXPECT_TRUE(strain.row_shape.empty());
  EXPECT_EQ(strain.step, (std::vector<std::int64_t>{0, 10, 20}));
  EXPECT_EQ(strain.time, (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(strain.value, (std::vector<double>{0.0, 0.01, 0.02}));
  const H5mdObservable stress = reader.read_observable("stress");
  EXPECT_EQ(stress.row_shape, (std::vector<hsize_t>{2, 2}));
  EXPECT_EQ(stress.value, (std::vector<double>{1, 0.3, 0.3, 1, 2, 0.3, 0.3, 0, 3, 0.3, 0.3, -1}));
  EXPECT_EQ(reader.read_observable("nested/triple").row_shape, (std::vector<hsize_t>{3}));
  EXPECT_THROW(reader.read_observable("absent"), InputError);
}

TEST_F(H5mdTest, AnalysisArraysAreRewritten) {
  const std::filesystem::path path = temp_path("run.h5");
  {
    H5mdWriter writer = create_run(path);
    writer.write_analysis_array("msd/curve", std::vector<double>{1, 2, 3, 4}, {2, 2},
                                {{"unit", std::string("d^2")}, {"fit_from", 2.0}});
  }
  {
    H5mdWriter writer = H5mdWriter::open_for_append(path, kGrains);
    writer.write_analysis_array("msd/curve", std::vector<double>{5, 6, 7}, {},
                                {{"unit", std::string("d^2 (rewritten)")}});
  }
  const H5mdReader reader(path);
  ASSERT_TRUE(reader.has_analysis_array("msd/curve"));
  const H5mdArray curve = reader.read_analysis_array("msd/curve");
  EXPECT_EQ(curve.shape, (std::vector<hsize_t>{3}));
  EXPECT_EQ(curve.data, (std::vector<double>{5, 6, 7}));
  const h5::File file = h5::open_file(path, h5::Access::kReadOnly);
  const h5::Dataset dataset = h5::open_dataset(file, "analysis/msd/curve");
  EXPECT_EQ(h5::read_string_attribute(dataset, "unit"), "d^2 (rewritten)");
  EXPECT_FALSE(h5::has_attribute(dataset, "fit_from"));
  EXPECT_THROW(reader.read_analysis_array("absent"), InputError);
}

// Every dataset of both files: same paths, shapes, types and bytes.
void expect_identical_datasets(const std::filesystem::path& a, const std::filesystem::path& b) {
  const h5::File file_a = h5::open_file(a, h5::Access::kReadOnly);
  const h5::File file_b = h5::open_file(b, h5::Access::kReadOnly);
  const std::vector<std::string> paths = h5::dataset_paths_below(file_a);
  ASSERT_EQ(paths, h5::dataset_paths_below(file_b));
  for (const std::string& path : paths) {
    const h5::Dataset dataset_a = h5::open_dataset(file_a, path);
    const h5::Dataset dataset_b = h5::open_dataset(file_b, path);
    ASSERT_EQ(h5::shape_of(dataset_a), h5::shape_of(dataset_b)) << path;
    const std::string type = h5::type_description(dataset_a);
    ASSERT_EQ(type, h5::type_description(dataset_b)) << path;
    if (type == "float64") {
      const std::vector<double> values_a = h5::read_all<double>(dataset_a);
      const std::vector<double> values_b = h5::read_all<double>(dataset_b);
      ASSERT_EQ(values_a.size(), values_b.size());
      EXPECT_EQ(std::memcmp(values_a.data(), values_b.data(), values_a.size() * sizeof(double)), 0)
          << path;
    } else {
      EXPECT_EQ(h5::read_all<std::int64_t>(dataset_a), h5::read_all<std::int64_t>(dataset_b))
          << path;
    }
  }
}

TEST_F(H5mdTest, ResumeAfterTruncationMatchesAnUninterruptedRunBitForBit) {
  const std::filesystem::path straight = temp_path("straight.h5");
  {
    H5mdWriter writer = create_run(straight);
    for (int k = 0; k < 10; ++k) append_row(writer, k);
  }

  const std::filesystem::path resumed = temp_path("resumed.h5");
  std::map<std::string, std::int64_t> checkpoint_rows;
  {
    H5mdWriter writer = create_run(resumed);
    for (int k = 0; k < 6; ++k) append_row(writer, k);
    writer.flush();
    checkpoint_rows = writer.row_counts();  // what the checkpoint after row 6 records
    // The run goes on past the checkpoint (creating "late" at row 8), then dies.
    for (int k = 6; k < 10; ++k) append_row(writer, k);
  }
  EXPECT_EQ(checkpoint_rows.at("observables/strain"), 6);
  EXPECT_EQ(checkpoint_rows.at(std::string(kPositionSeries)), 6);
  EXPECT_FALSE(checkpoint_rows.contains("observables/late"));
  {
    H5mdWriter writer = H5mdWriter::open_for_append(resumed, kGrains);
    EXPECT_EQ(writer.row_counts().at("observables/late"), 2);
    writer.truncate(checkpoint_rows);
    for (const auto& [key, rows] : writer.row_counts()) {
      EXPECT_EQ(rows, key == "observables/late" ? 0 : 6) << key;
    }
    writer.declare_observable("stress", {2, 2});  // the resumed run declares again
    for (int k = 6; k < 10; ++k) append_row(writer, k);
    writer.close();
  }
  expect_identical_datasets(straight, resumed);
  EXPECT_EQ(H5mdReader(resumed).frame_count(), 10);
}

TEST_F(H5mdTest, ResumeRefusesFilesThatDoNotMatchTheCheckpoint) {
  const std::filesystem::path path = temp_path("run.h5");
  {
    H5mdWriter writer = create_run(path);
    for (int k = 0; k < 3; ++k) append_row(writer, k);
  }
  ::testing::internal::CaptureStderr();
  EXPECT_THROW(H5mdWriter::open_for_append(path, kGrains + 1), InputError);
  {
    H5mdWriter writer = H5mdWriter::open_for_append(path, kGrains);
    std::map<std::string, std::int64_t> rows = writer.row_counts();
    rows["observables/strain"] = 4;  // more rows than the file holds
    try {
      writer.truncate(rows);
      ADD_FAILURE();
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("observables/strain"), std::string::npos);
    }
    EXPECT_THROW(writer.truncate({{"observables/unknown", 2}}), InputError);
  }
  EXPECT_THROW(H5mdWriter::open_for_append(temp_path("missing.h5"), kGrains), InputError);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST_F(H5mdTest, ReaderRefusesForeignAndBrokenFilesClearly) {
  const std::filesystem::path foreign = temp_path("foreign.h5");
  {
    const h5::File file = h5::create_file(foreign);
    h5::require_group(file, "data");
  }
  const std::filesystem::path other_creator = temp_path("other.h5");
  { H5mdWriter writer = create_run(other_creator); }
  {
    const h5::File file = h5::open_file(other_creator, h5::Access::kReadWrite);
    h5::write_attribute(h5::open_group(file, "h5md/creator"), "name", std::string_view("gromacs"));
  }
  const std::filesystem::path text = temp_path("notes.txt");
  std::ofstream(text) << "hello\n";

  const auto message_of = [](const std::filesystem::path& path) {
    try {
      H5mdReader reader(path);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("(no error)");
  };
  ::testing::internal::CaptureStderr();
  EXPECT_NE(message_of(foreign).find("not a shearcell run file"), std::string::npos);
  EXPECT_NE(message_of(foreign).find("foreign.h5"), std::string::npos);
  EXPECT_NE(message_of(other_creator).find("written by 'gromacs'"), std::string::npos);
  EXPECT_NE(message_of(text).find("not an HDF5 file"), std::string::npos);
  EXPECT_NE(message_of(temp_path("missing.h5")).find("no such file"), std::string::npos);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST_F(H5mdTest, DescribeNamesTheRunAndItsDatasets) {
  const std::filesystem::path path = temp_path("run.h5");
  {
    H5mdWriter writer = create_run(path);
    for (int k = 0; k < 3; ++k) append_row(writer, k);
  }
  const std::string description = H5mdReader(path).describe();
  EXPECT_NE(description.find("5 grains, 3 frames"), std::string::npos) << description;
  EXPECT_NE(description.find("/particles/grains/position/value  dataset float64 (3, 5, 2)"),
            std::string::npos)
      << description;
  EXPECT_NE(description.find("@boundary = [\"periodic\", \"periodic\"]"), std::string::npos)
      << description;
  EXPECT_NE(description.find("/observables/stress/value  dataset float64 (3, 2, 2)"),
            std::string::npos)
      << description;
}

TEST_F(H5mdTest, CreateRejectsInconsistentArguments) {
  EXPECT_THROW(H5mdWriter::create(temp_path("a.h5"), 0, {}, "v"), RunError);
  EXPECT_THROW(H5mdWriter::create(temp_path("b.h5"), 3, diameters(), "v"), RunError);
  H5mdWriter writer = create_run(temp_path("c.h5"));
  const FrameData frame = frame_data(0);
  const std::vector<double> short_array(kGrains - 1, 0.0);
  EXPECT_THROW(writer.append_frame(0, 0.0, frame.edges, short_array, frame.y, frame.vx, frame.vy,
                                   frame.omega),
               RunError);
}

}  // namespace
}  // namespace shearcell::io
