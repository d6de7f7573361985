#pragma once
// Private to the camera sources: copying a decoded image into the caller's buffer.

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace homeward::drivers::detail {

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
