#pragma once

// A test fixture with its own empty folder under the system's temporary folder, named for
// the test and removed after it.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>

namespace facetlab::test {

class ScratchDirTest : public ::testing::Test {
 protected:
  // `prefix` starts the folder's name ("facetlab_cli_"), the test's name ends it.
  explicit ScratchDirTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

}  // namespace facetlab::test
