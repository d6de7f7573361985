#pragma once
// The EuRoC ASL layout: mav0/cam0 and mav0/cam1, each with data.csv (timestamp in ns, file
// name; CRLF line ends and the "#timestamp [ns],filename" header as distributed), data/ and
// sensor.yaml (plain YAML with comments: T_BS, intrinsics [fu, fv, cu, cv], radial-tangential
// distortion [k1, k2, p1, p2], resolution, rate_hz). Images are paired by timestamp. The pair
// is undistorted and rectified with OpenCV's stereoRectify from the two T_BS, so rows
// correspond as the stereo matcher requires.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "homeward/drivers/camera/stereo_source.hpp"

namespace homeward::drivers {

class EurocSource final : public StereoSource {
 public:
  EurocSource(const std::string& dir, const SourceOptions& options);
  ~EurocSource() override;
  bool next(const StereoImageBuffer& out, StereoCapture& capture) override;
  double rate_hz() const override { return rate_hz_; }
  long remaining() const override;
  std::string describe() const override;
  const std::string& error() const override { return error_; }
  std::size_t skipped_frames() const override { return skipped_; }
  /// The rectified pair's model at the calibrated resolution.
  StereoCamera camera() const;
  /// T_body_camera: the rectified left camera in the body (IMU) frame, from cam0's T_BS.
  cv::Matx44d T_body_camera() const;
  /// Images in cam0 or cam1 with no partner of the same timestamp (skipped).
  std::size_t unpaired() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double rate_hz_ = 20.0;
  std::string error_;
  std::size_t skipped_ = 0;
};

}  // namespace homeward::drivers
