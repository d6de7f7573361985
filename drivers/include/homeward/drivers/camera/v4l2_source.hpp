#pragma once
// A UVC stereo camera (such as the ZED) through V4L2: one device delivering side-by-side YUYV
// frames, twice as wide as each eye. Memory-mapped streaming (VIDIOC_REQBUFS, QBUF, DQBUF); the
// luma channel gives the 8-bit grayscale pair. The camera is rectified on board; its
// calibration is given by the caller.

#include <string>

#include "homeward/drivers/camera/stereo_source.hpp"

namespace homeward::drivers {

class V4l2Source final : public StereoSource {
 public:
  /// eye_width x height per image (the device delivers 2 * eye_width x height). Throws
  /// std::runtime_error naming the device when it cannot be opened or configured.
  V4l2Source(const std::string& device, uint16_t eye_width, uint16_t height, double rate_hz,
             const ipc::StereoCalibration& calibration);
  ~V4l2Source() override;
  bool next(ipc::StereoFrame& frame) override;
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
  ipc::StereoCalibration calibration_;
  Buffer buffers_[4];
  unsigned buffer_count_ = 0;
  uint64_t sequence_ = 0;
  std::string error_;
};

}  // namespace homeward::drivers
