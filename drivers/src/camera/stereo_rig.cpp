#include "homeward/drivers/camera/stereo_rig.hpp"

#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace homeward::drivers {

namespace {

void check_camera(const PinholeCamera& c, const std::string& which, const std::string& source) {
  if (!(c.K(0, 0) > 0.0) || !(c.K(1, 1) > 0.0) || c.size.width <= 0 || c.size.height <= 0) {
    throw std::runtime_error(source + ": the " + which +
                             " camera needs positive focal lengths and image size");
  }
  if (c.distortion.size() != 4 && c.distortion.size() != 5 && c.distortion.size() != 8) {
    throw std::runtime_error(source + ": the " + which +
                             " camera's distortion must have 4, 5 or 8 coefficients (k1 k2 p1 "
                             "p2 [k3 [k4 k5 k6]]), not " +
                             std::to_string(c.distortion.size()));
  }
}

}  // namespace

StereoRectifier::StereoRectifier(const StereoRig& rig) : size_(rig.left.size) {
  check_camera(rig.left, "left", rig.source);
  check_camera(rig.right, "right", rig.source);
  if (rig.left.size != rig.right.size) {
    throw std::runtime_error(rig.source + ": the two cameras differ in image size");
  }
  if (cv::norm(rig.r_right_left_in_right) < 1e-4) {
    throw std::runtime_error(rig.source + ": the baseline is zero");
  }
  cv::Mat R1, R2, P1, P2, Q;
  // Zero disparity at infinity, and alpha 0: only valid pixels in the rectified images.
  cv::stereoRectify(rig.left.K, rig.left.distortion, rig.right.K, rig.right.distortion, size_,
                    rig.C_right_left, rig.r_right_left_in_right, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0);
  cv::initUndistortRectifyMap(rig.left.K, rig.left.distortion, R1, P1, size_, CV_16SC2, map_lx_,
                              map_ly_);
  cv::initUndistortRectifyMap(rig.right.K, rig.right.distortion, R2, P2, size_, CV_16SC2, map_rx_,
                              map_ry_);
  // P2 = [f 0 cx -f*b; ...]: the baseline is -P2(0,3) / f.
  camera_ = StereoCamera{P1.at<double>(0, 0),
                         P1.at<double>(1, 1),
                         P1.at<double>(0, 2),
                         P1.at<double>(1, 2),
                         -P2.at<double>(0, 3) / P2.at<double>(0, 0),
                         size_.width,
                         size_.height};
  if (!(camera_.baseline_m > 0.0)) {
    throw std::runtime_error(rig.source +
                             ": the right camera is not to the right of the left one (check the "
                             "sign of the baseline or swap the cameras)");
  }
  C_rectified_left_ = cv::Matx33d(R1);
}

void StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& out_left,
                              cv::Mat& out_right) const {
  cv::remap(left, out_left, map_lx_, map_ly_, cv::INTER_LINEAR);
  cv::remap(right, out_right, map_rx_, map_ry_, cv::INTER_LINEAR);
}

}  // namespace homeward::drivers
