// checkpoint.h5: bit-exact round trips, atomic replacement, and clear refusals of every kind of
// bad file (truncated, corrupted, foreign, not HDF5, missing).
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "io_test_directory.h"
#include "src/core/errors.h"
#include "src/io/checkpoint_file.h"
#include "src/io/hdf5.h"

namespace shearcell::io {
namespace {

using CheckpointFileTest = testing::IoTestDirectory;

CheckpointData awkward_data() {
  using Limits = std::numeric_limits<double>;
  CheckpointData data;
  data.reals["positions"] = {-0.0,
                             0.0,
                             Limits::denorm_min(),
                             -Limits::denorm_min() * 3,
                             1e308,
                             -Limits::max(),
                             Limits::infinity(),
                             -Limits::infinity(),
                             std::bit_cast<double>(std::uint64_t{0x7ff8dead0000beefULL}),
                             0.1,
                             1.0 / 3.0};
  data.reals["empty"] = {};
  data.reals["rng/normal_cache"] = {0.5};
  data.integers["contacts/pairs"] = {std::numeric_limits<std::int64_t>::min(), -1, 0, 1,
                                     std::numeric_limits<std::int64_t>::max()};
  data.integers["step"] = {123456789012345LL};
  data.integers["none"] = {};
  data.texts["config"] = "[grains]\ncount = 400\n";
  data.texts["empty"] = "";
  data.texts["binary"] = std::string("a\0b\xff\x01", 5);
  data.texts["utf8"] = "\xce\xb3\xcc\x87";
  return data;
}

void expect_bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i])) << i;
  }
}

std::string message_of_reading(const std::filesystem::path& path) {
  try {
    read_checkpoint(path);
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

TEST_F(CheckpointFileTest, RoundTripIsBitExact) {
  const std::filesystem::path path = temp_path("checkpoint.h5");
  const CheckpointData written = awkward_data();
  write_checkpoint_atomically(path, written);
  const CheckpointData read = read_checkpoint(path);
  ASSERT_EQ(read.reals.size(), written.reals.size());
  for (const auto& [name, values] : written.reals) {
    ASSERT_TRUE(read.reals.contains(name)) << name;
    expect_bitwise_equal(read.reals.at(name), values);
  }
  EXPECT_EQ(read.integers, written.integers);
  EXPECT_EQ(read.texts, written.texts);
  EXPECT_TRUE(is_checkpoint_file(path));
  EXPECT_FALSE(std::filesystem::exists(temp_path("checkpoint.h5.tmp")));
}

TEST_F(CheckpointFileTest, ReplacementIsAtomicAndAFailedWriteKeepsThePreviousCheckpoint) {
  const std::filesystem::path path = temp_path("checkpoint.h5");
  CheckpointData first;
  first.integers["step"] = {1};
  write_checkpoint_atomically(path, first);
  CheckpointData second;
  second.integers["step"] = {2};
  write_checkpoint_atomically(path, second);
  EXPECT_EQ(read_checkpoint(path).integers.at("step"), std::vector<std::int64_t>{2});

  // "a" as an array and as a group cannot both exist: HDF5 fails in the middle of the write.
  CheckpointData conflicting;
  conflicting.reals["a"] = {1.0};
  conflicting.reals["a/b"] = {2.0};
  ::testing::internal::CaptureStderr();
  EXPECT_THROW(write_checkpoint_atomically(path, conflicting), RunError);
  CheckpointData invalid_name;
  invalid_name.texts["../escape"] = "x";
  EXPECT_THROW(write_checkpoint_atomically(path, invalid_name), RunError);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_FALSE(std::filesystem::exists(temp_path("checkpoint.h5.tmp")));
  EXPECT_EQ(read_checkpoint(path).integers.at("step"), std::vector<std::int64_t>{2});
}

TEST_F(CheckpointFileTest, RefusesATruncatedCheckpoint) {
  const std::filesystem::path path = temp_path("checkpoint.h5");
  write_checkpoint_atomically(path, awkward_data());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  ::testing::internal::CaptureStderr();
  const std::string message = message_of_reading(path);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_NE(message.find("corrupted checkpoint"), std::string::npos) << message;
  EXPECT_NE(message.find("checkpoint.h5"), std::string::npos) << message;
  EXPECT_FALSE(is_checkpoint_file(path));
}

TEST_F(CheckpointFileTest, ChecksumCatchesAFlippedDataByte) {
  const std::filesystem::path path = temp_path("checkpoint.h5");
  CheckpointData data = awkward_data();
  data.reals["field"] = std::vector<double>(64, 1.5);
  write_checkpoint_atomically(path, data);
  haddr_t offset;
  {
    const h5::File file = h5::open_file(path, h5::Access::kReadOnly);
    offset = H5Dget_offset(h5::open_dataset(file, "reals/field").id());
  }
  ASSERT_NE(offset, HADDR_UNDEF);
  {
    std::fstream stream(path, std::ios::in | std::ios::out | std::ios::binary);
    stream.seekg(static_cast<std::streamoff>(offset + 8 * 10 + 3));
    char byte = 0;
    stream.read(&byte, 1);
    byte = static_cast<char>(byte ^ 0x10);
    stream.seekp(static_cast<std::streamoff>(offset + 8 * 10 + 3));
    stream.write(&byte, 1);
  }
  const std::string message = message_of_reading(path);
  EXPECT_NE(message.find("corrupted checkpoint"), std::string::npos) << message;
  EXPECT_NE(message.find("checksum mismatch"), std::string::npos) << message;
}

TEST_F(CheckpointFileTest, RefusesAForeignHdf5File) {
  const std::filesystem::path path = temp_path("foreign.h5");
  {
    const h5::File file = h5::create_file(path);
    h5::write_dataset<double>(file, "reals/x", std::vector<double>{1.0}, std::array<hsize_t, 1>{1});
  }
  const std::string message = message_of_reading(path);
  EXPECT_NE(message.find("not a checkpoint (foreign file"), std::string::npos) << message;
  EXPECT_FALSE(is_checkpoint_file(path));

  const std::filesystem::path newer = temp_path("newer.h5");
  write_checkpoint_atomically(newer, awkward_data());
  {
    const h5::File file = h5::open_file(newer, h5::Access::kReadWrite);
    h5::write_attribute(file, "format_version", std::int64_t{2});
  }
  // Changed behind the envelope's back: refused by the whole-file checksum, before HDF5 reads it.
  const std::string changed = message_of_reading(newer);
  EXPECT_NE(changed.find("corrupted checkpoint (grown"), std::string::npos) << changed;
  // Without an envelope (its signature blanked) the content checks run: the version is named.
  {
    std::fstream f(newer, std::ios::binary | std::ios::in | std::ios::out);
    f.write(std::string(32, '\0').data(), 32);
  }
  EXPECT_NE(message_of_reading(newer).find("format version 2"), std::string::npos);
}

TEST_F(CheckpointFileTest, AnyDamagedOrTruncatedByteIsRefusedBeforeHdf5ParsesTheFile) {
  const std::filesystem::path path = temp_path("checkpoint.h5");
  write_checkpoint_atomically(path, awkward_data());
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 1024u);
  for (const std::size_t at :
       {std::size_t{600}, bytes.size() / 2, bytes.size() * 3 / 4, bytes.size() - 1}) {
    std::string damaged = bytes;
    damaged[at] ^= 0x5a;
    std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
    const std::string message = message_of_reading(path);
    EXPECT_NE(message.find("file checksum mismatch"), std::string::npos) << at << ": " << message;
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() - 100);
  EXPECT_NE(message_of_reading(path).find("truncated"), std::string::npos);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  EXPECT_NO_THROW(read_checkpoint(path));
}

TEST_F(CheckpointFileTest, RefusesTextAndMissingFiles) {
  const std::filesystem::path text = temp_path("checkpoint.txt");
  std::ofstream(text) << "step = 12\n";
  const std::string text_message = message_of_reading(text);
  EXPECT_NE(text_message.find("not a checkpoint (not an HDF5 file"), std::string::npos)
      << text_message;
  const std::string missing_message = message_of_reading(temp_path("missing.h5"));
  EXPECT_NE(missing_message.find("no such file"), std::string::npos) << missing_message;
  EXPECT_NE(missing_message.find("missing.h5"), std::string::npos) << missing_message;
  EXPECT_FALSE(is_checkpoint_file(text));
  EXPECT_FALSE(is_checkpoint_file(temp_path("missing.h5")));
  EXPECT_THROW(read_checkpoint(directory_), InputError);
}

TEST_F(CheckpointFileTest, ChecksumDependsOnNamesAndValues) {
  CheckpointData a;
  a.reals["x"] = {1.0, 2.0};
  CheckpointData b = a;
  EXPECT_EQ(checkpoint_checksum(a), checkpoint_checksum(b));
  b.reals["x"][1] = std::nextafter(2.0, 3.0);
  EXPECT_NE(checkpoint_checksum(a), checkpoint_checksum(b));
  CheckpointData c;
  c.reals["y"] = {1.0, 2.0};
  EXPECT_NE(checkpoint_checksum(a), checkpoint_checksum(c));
  CheckpointData d;
  d.integers["x"] = {std::bit_cast<std::int64_t>(1.0), std::bit_cast<std::int64_t>(2.0)};
  EXPECT_NE(checkpoint_checksum(a), checkpoint_checksum(d));
  EXPECT_EQ(checkpoint_checksum(a).size(), 16u);
}

}  // namespace
}  // namespace shearcell::io
