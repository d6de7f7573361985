#pragma once
// Refinement of a camera pose against fixed landmarks: the stereo reprojection error of each
// reference landmark into the current left and right images, under a robust (Cauchy) loss,
// starting from MLESAC's estimate; Levenberg-Marquardt on SE(3) with analytic Jacobians. Returns
// the pose and its covariance on a left perturbation xi = [rho; phi] of T_cur_ref (homeward's
// convention, se3.hpp).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "homeward/common/config.hpp"
#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"

namespace homeward::perception {

struct StereoObservation {
  Eigen::Vector3d p_ref;  // the landmark in the reference frame (fixed)
  double u = 0.0;         // its observation in the current left image
  double v = 0.0;
  double u_right = 0.0;  // and the current right image (same row when rectified)
  double sigma_px = 1.0;
  bool has_right = true;  // false: seen in the left image only (a far or unmatched feature)
};

struct RefineConfig {
  // analytic: the Levenberg-Marquardt here (analytic Jacobians, a 6x6 solve); ceres: Ceres, the
  // reference (ceres_reference.hpp), where the build has it.
  std::string solver = "analytic";
  double cauchy_scale = 2.0;  // in units of sigma
  int max_iterations = 10;
  double function_tolerance = 1e-6;  // stop when a step lowers the cost by less than this share
  double inlier_threshold = 3.0;     // whitened reprojection error for counting inliers

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct RefineResult {
  bool ok = false;
  Transform T_cur_ref;
  Matrix6d covariance = Matrix6d::Identity();
  int inliers = 0;
  double final_cost = 0.0;
};

/// The whitened reprojection error of one observation, RMS over its coordinates, in sigmas.
double reprojection_error(const Transform& T_cur_ref, const StereoObservation& o,
                          const StereoCamera& calibration);

/// By config.solver. With want_covariance false the covariance is left at identity (it costs as
/// much as the solve): intermediate passes skip it.
RefineResult refine_pose(const Transform& T_cur_ref_initial,
                         const std::vector<StereoObservation>& observations,
                         const StereoCamera& calibration, const RefineConfig& config,
                         bool want_covariance = true);

/// The hand-written refiner, whichever config.solver names.
RefineResult refine_pose_analytic(const Transform& T_cur_ref_initial,
                                  const std::vector<StereoObservation>& observations,
                                  const StereoCamera& calibration, const RefineConfig& config,
                                  bool want_covariance = true);

}  // namespace homeward::perception
