#pragma once
// Stereo landmarks: left-right matching along rectified rows within a disparity range, and
// triangulation with a 3x3 covariance from pixel noise.
//
// For a rectified pair with focal length f, principal point (cx, cy) and baseline b, a left
// pixel (u, v) with disparity d = u - u_right triangulates to
//   z = f b / d,  x = (u - cx) z / f,  y = (v - cy) z / f.
// With independent pixel noise sigma on u, v and u_right, first-order propagation gives
// Sigma = sigma^2 J J^T, J = d(x, y, z)/d(u, v, u_right) (Matthies and Shafer 1987).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "homeward/common/config.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/features.hpp"

namespace homeward::perception {

struct StereoConfig {
  // block: the right image's column by block matching along the row for each left keypoint
  // (stereo_block_matching.hpp); descriptor: features extracted in the right image too, matched
  // by descriptor, then refined by block matching.
  std::string method = "block";
  int block_half_size = 4;                // the window is (2h + 1)^2 pixels
  double block_uniqueness = 0.9;          // best cost at most this times any other disparity's
  double block_max_mean_difference = 20;  // grey levels per pixel, means removed
  double min_disparity_px = 0.5;
  double max_disparity_px = 150.0;
  double max_row_error_px = 1.5;
  int max_descriptor_distance = 60;  // ORB Hamming
  double ratio = 0.85;               // best / second best
  double pixel_sigma_px = 0.7;
  // Farther stereo points go to the left-image-only and motion-triangulation sets instead. On
  // KITTI seq1, 40 m would cut the drift from 0.97% to 0.56% (a disparity bias of 0.1 px is 1%
  // of depth at 40 m there, 2% at 80 m), but the bench's camera (b = 0.12 m) then cannot
  // relocalize after a camera blackout within 2 s (fault camera_black goes to MANUAL): its
  // far points carry the map. Kept at 80 m until the estimator weights depth by disparity.
  double max_depth_m = 80.0;
  bool subpixel = true;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct StereoLandmarks {
  std::vector<Eigen::Vector3d> points;  // left camera (sensor) frame
  std::vector<Eigen::Matrix3d> covariances;
  std::vector<Eigen::Vector2d> left_px;  // (u, v)
  std::vector<double> right_u;           // NaN for a landmark triangulated from motion
  std::vector<int> octave;
  std::vector<uint8_t> from_motion;  // 1: triangulated across keyframes, not in stereo
  cv::Mat descriptors;               // row i describes landmark i
  std::size_t size() const { return points.size(); }
  bool stereo(std::size_t i) const { return from_motion.empty() || from_motion[i] == 0; }
};

/// Left-image features that found no stereo partner: candidates for triangulation from motion,
/// and 2D observations for pose estimation.
struct MonoFeatures {
  std::vector<Eigen::Vector2d> px;
  std::vector<int> octave;
  cv::Mat descriptors;
  std::size_t size() const { return px.size(); }
};

/// Triangulates one stereo observation; returns false for a disparity out of range.
bool triangulate(const StereoCamera& c, double u, double v, double u_right, double pixel_sigma,
                 Eigen::Vector3d& p, Eigen::Matrix3d& cov);

/// With the images given, each match's right-image column is refined to sub-pixel precision by
/// block matching along the row (SAD over a window, parabola through the minimum), as
/// libviso2 does: keypoints found on coarse pyramid levels are otherwise quantised to their
/// level's pixel, which at small disparities is most of the depth error.
StereoLandmarks match_stereo(const Features& left, const Features& right,
                             const StereoCamera& calibration, const StereoConfig& config,
                             int norm_type, const cv::Mat& left_image = cv::Mat(),
                             const cv::Mat& right_image = cv::Mat(),
                             MonoFeatures* unmatched = nullptr);

/// Landmarks from the right-image column found for each left keypoint (NaN: none) and its pixel
/// sigma: triangulated, bounded in depth; the left keypoints left over go to unmatched.
StereoLandmarks landmarks_from_matches(const Features& left, const std::vector<double>& u_right,
                                       const std::vector<double>& sigma,
                                       const StereoCamera& calibration, const StereoConfig& config,
                                       MonoFeatures* unmatched);

/// The sub-pixel column in right of the block around (u_left, v) of left, searched within
/// +-radius of u_right_guess. Returns u_right_guess when the block does not fit or the minimum
/// lies on the search border.
double refine_disparity(const cv::Mat& left, const cv::Mat& right, double u_left, double v,
                        double u_right_guess, int half_window = 5, int radius = 3);

}  // namespace homeward::perception
