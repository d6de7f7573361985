#pragma once
// Private to the camera sources: copying a decoded image into a StereoFrame's buffer.

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "homeward/ipc/stereo_frame.hpp"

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

/// The calibration of an image resized from (w0, h0) to (w, h).
inline ipc::StereoCalibration scale_calibration(const ipc::StereoCalibration& c, int w0, int h0,
                                                int w, int h) {
  const double sx = static_cast<double>(w) / w0;
  const double sy = static_cast<double>(h) / h0;
  ipc::StereoCalibration s = c;
  s.fx = c.fx * sx;
  s.fy = c.fy * sy;
  // Pixel centres: x' + 0.5 = (x + 0.5) * s.
  s.cx = (c.cx + 0.5) * sx - 0.5;
  s.cy = (c.cy + 0.5) * sy - 0.5;
  return s;
}

}  // namespace homeward::drivers::detail
