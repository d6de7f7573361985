#pragma once
// Stereo correspondence for the left image's keypoints by block matching along the rectified
// row of the right image, instead of extracting and describing features in the right image:
// the local method of Scharstein and Szeliski's taxonomy (2002), as OpenCV's StereoBM runs it
// densely. For each keypoint the cost of every disparity in range is the sum of absolute
// differences over a (2h+1)^2 window, each window's mean removed first (so a gain offset
// between the two cameras costs nothing); the winner must be an interior minimum, clearly
// below every other disparity's cost (the uniqueness ratio), and is refined to sub-pixel by a
// parabola through its neighbours. One frame's right-image extraction and matching cost a few
// keypoints' windows.

#include <memory>
#include <vector>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/features.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {

class StereoBlockMatcher {
 public:
  explicit StereoBlockMatcher(const StereoConfig& config);
  ~StereoBlockMatcher();
  StereoBlockMatcher(const StereoBlockMatcher&) = delete;
  StereoBlockMatcher& operator=(const StereoBlockMatcher&) = delete;

  /// The right-image column of each left keypoint (NaN where no unique match lies in the
  /// disparity range), to full-resolution sub-pixel precision.
  std::vector<double> columns(const Features& left, const cv::Mat& left_image,
                              const cv::Mat& right_image);
  /// Stereo landmarks of the left keypoints; the rest go to unmatched.
  StereoLandmarks match(const Features& left, const cv::Mat& left_image, const cv::Mat& right_image,
                        const StereoCamera& calibration, MonoFeatures* unmatched);

  struct Costs;

 private:
  double search_row(const cv::Mat& left, const cv::Mat& right, const cv::Mat& right_integral,
                    int ul, int vr, int h, int u_first, int u_last, double uniqueness);

  StereoConfig config_;
  cv::Mat left_half_, right_half_, right_integral_, right_half_integral_;
  std::unique_ptr<Costs> costs_;
};

}  // namespace homeward::perception
