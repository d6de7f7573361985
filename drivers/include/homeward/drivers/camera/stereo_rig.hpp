#pragma once
// A calibrated stereo rig as its calibration files describe it (two pinhole cameras with
// radial-tangential distortion and the pose of the right camera in the left one), and the
// rectification that turns its raw pairs into the row-aligned pairs stereo matching needs.
// The rectification maps are computed once (cv::stereoRectify, initUndistortRectifyMap) and
// every pair is remapped with them.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "homeward/common/stereo_camera.hpp"

namespace homeward::drivers {

struct PinholeCamera {
  cv::Matx33d K = cv::Matx33d::eye();
  /// k1, k2, p1, p2[, k3]: OpenCV's order for the radial-tangential (Brown-Conrady) model.
  std::vector<double> distortion = {0.0, 0.0, 0.0, 0.0};
  cv::Size size;
};

struct StereoRig {
  PinholeCamera left;
  PinholeCamera right;
  /// p_in_right = C_right_left * p_in_left + r_right_left_in_right (metres): the R and T of
  /// cv::stereoCalibrate and cv::stereoRectify.
  cv::Matx33d C_right_left = cv::Matx33d::eye();
  cv::Vec3d r_right_left_in_right;
  /// Where the calibration came from, for error messages.
  std::string source;
};

class StereoRectifier {
 public:
  /// Throws std::runtime_error (naming rig.source) when the rig cannot be rectified: a
  /// non-positive focal length, sizes that differ, a baseline of zero.
  explicit StereoRectifier(const StereoRig& rig);

  /// Rectifies a raw pair (8-bit gray at the calibrated size) into out_left and out_right.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& out_left,
               cv::Mat& out_right) const;
  /// The rectified pair's model (the left rectified camera's intrinsics, the baseline, the
  /// calibrated size).
  const StereoCamera& camera() const { return camera_; }
  /// C_rectified_left: the rotation from the raw left camera to the rectified one, which moves
  /// every extrinsic given for the raw camera onto the rectified one.
  const cv::Matx33d& C_rectified_left() const { return C_rectified_left_; }
  cv::Size size() const { return size_; }

 private:
  cv::Size size_;
  cv::Mat map_lx_, map_ly_, map_rx_, map_ry_;
  StereoCamera camera_{};
  cv::Matx33d C_rectified_left_ = cv::Matx33d::eye();
};

}  // namespace homeward::drivers
