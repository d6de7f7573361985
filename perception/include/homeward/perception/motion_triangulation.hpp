#pragma once
// Far landmarks from motion (Warren et al. 2019, IV-A): at 25 m a 0.12 m baseline gives under
// 2 px of disparity, too little for stereo depth, so features the stereo matcher could not
// place are matched between consecutive keyframes' left images and triangulated across the
// keyframe baseline VO measured. The point is the midpoint of the closest approach of the two
// rays; its covariance propagates pixel noise through that construction (numerically, four
// coordinates), so a far, low-parallax point carries the large depth uncertainty it has.

#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {

struct MotionTriangulationConfig {
  double min_parallax_rad = 0.01;  // about 0.6 degrees between the rays
  double max_reprojection_px = 1.5;
  double ratio = 0.8;
  int max_descriptor_distance = 50;
  double pixel_sigma_px = 0.7;
  double max_depth_m = 300.0;
};

/// Triangulates one feature seen at (u1, v1) in the previous keyframe and (u2, v2) in the new
/// one. Returns false when the rays diverge, are too parallel, or the point is behind a camera.
bool triangulate_two_views(const StereoCamera& c, const Transform& T_new_previous,
                           const Eigen::Vector2d& px_previous, const Eigen::Vector2d& px_new,
                           const MotionTriangulationConfig& config, Eigen::Vector3d& p_new);

/// Landmarks in the new keyframe's frame, marked from_motion, with right_u NaN.
StereoLandmarks triangulate_from_motion(const MonoFeatures& previous, const MonoFeatures& current,
                                        const Transform& T_new_previous,
                                        const StereoCamera& calibration,
                                        const MotionTriangulationConfig& config, int norm_type);

}  // namespace homeward::perception
