#pragma once
// A UVC stereo camera (such as the ZED) through V4L2: one device delivering side-by-side YUYV
// frames, twice as wide as each eye. Memory-mapped streaming (VIDIOC_REQBUFS, QBUF, DQBUF); the
// luma channel gives the 8-bit grayscale pair. A ZED's UVC stream is raw (distorted, not
// rectified): each pair is rectified with the rig's calibration (its factory SN<serial>.conf or
// an OpenCV stereo calibration), the maps computed once at start.

#include <memory>
#include <string>

#include "homeward/drivers/camera/stereo_rig.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"

namespace homeward::drivers {

class V4l2Source final : public StereoSource {
 public:
  /// eye_width x height per image (the device delivers 2 * eye_width x height). Throws
  /// std::runtime_error naming the device when it cannot be opened or configured.
  V4l2Source(const std::string& device, uint16_t eye_width, uint16_t height, double rate_hz,
             const StereoRig& rig);
  ~V4l2Source() override;
  bool next(const StereoImageBuffer& out, StereoCapture& capture) override;
  double rate_hz() const override { return rate_hz_; }
  long remaining() const override { return -1; }
  std::string describe() const override;
  const std::string& error() const override { return error_; }

 private:
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  std::string device_;
  int fd_ = -1;
  uint16_t eye_width_;
  uint16_t height_;
  uint32_t bytes_per_line_ = 0;
  double rate_hz_;
  StereoRectifier rectifier_;
  cv::Mat raw_left_, raw_right_, rectified_left_, rectified_right_;
  Buffer buffers_[4];
  unsigned buffer_count_ = 0;
  uint64_t sequence_ = 0;
  std::string error_;
};

}  // namespace homeward::drivers
