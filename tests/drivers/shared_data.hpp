#pragma once
// Where the shared test data is: $HOMEWARD_DATA, else ../shared/data beside the checkout.
// Tests that need it skip with a message when it is absent.

#include <cstdlib>
#include <filesystem>
#include <string>

namespace homeward::test {

inline std::string shared_data_dir() {
  if (const char* env = std::getenv("HOMEWARD_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  return HOMEWARD_SOURCE_DIR "/../shared/data";
}

inline std::string kitti_seq1_dir() { return shared_data_dir() + "/kitti_odometry_seq1"; }

inline bool have_kitti_seq1() {
  return std::filesystem::is_directory(kitti_seq1_dir() + "/image_l");
}

}  // namespace homeward::test
