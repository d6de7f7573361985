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

inline std::string euroc_slice_dir() { return shared_data_dir() + "/euroc_MH_01_easy_150_299"; }

inline bool have_euroc_slice() {
  return std::filesystem::is_regular_file(euroc_slice_dir() +
                                          "/mav0/state_groundtruth_estimate0/data.csv");
}

}  // namespace homeward::test
