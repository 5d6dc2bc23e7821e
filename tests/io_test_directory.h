#pragma once
// A scratch directory per test for the file-layer tests, removed afterwards, with a check that the
// test left no HDF5 object open.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace shearcell::testing {

class IoTestDirectory : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = std::filesystem::temp_directory_path() /
                 ("shearcell_test_" + std::string(test->test_suite_name()) + "_" +
                  std::to_string(::getpid()) + "_" + test->name());
    std::filesystem::remove_all(directory_);
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override {
    std::filesystem::remove_all(directory_);
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
  }
  std::filesystem::path temp_path(const std::string& name) const { return directory_ / name; }
  std::filesystem::path directory_;
};

}  // namespace shearcell::testing
