#pragma once
// Private to the camera sources: copying a decoded image into the caller's buffer.

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "homeward/drivers/camera/stereo_source.hpp"

namespace homeward::drivers::detail {

/// Whether a width x height pair fits out; where it does not, error says so, naming what was
/// read (a file, a device) and both sizes.
inline bool fits(const StereoImageBuffer& out, int width, int height, const std::string& what,
                 std::string& error) {
  if (width <= static_cast<int>(out.max_width) && height <= static_cast<int>(out.max_height)) {
    return true;
  }
  error = what + ": " + std::to_string(width) + "x" + std::to_string(height) +
          " is larger than the buffer given (" + std::to_string(out.max_width) + "x" +
          std::to_string(out.max_height) + ")";
  return false;
}

/// Writes gray (8-bit) into dst as a packed width x height image, resizing with area
/// interpolation (the right filter for shrinking) when the sizes differ.
inline void store_gray(const cv::Mat& gray, int width, int height, uint8_t* dst) {
  cv::Mat out(height, width, CV_8UC1, dst);
  if (gray.cols == width && gray.rows == height) {
    gray.copyTo(out);
  } else {
    cv::resize(gray, out, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  }
}

}  // namespace homeward::drivers::detail
