#pragma once
// The residuals of the Ceres reference (ceres_reference.hpp), written for Ceres's automatic
// differentiation and central differences, so that none of the hand-written Jacobians enters:
//  - the stereo reprojection error of stereo_reprojection.hpp, (predicted - measured) / sigma
//    in (u, v, u_right), the right coordinate zero without a right measurement, a point closer
//    than 1 mm in front of the camera costing 1e3 per coordinate with no gradient (the
//    hand-written solvers' convention);
//  - the relative-pose prior e = log(T_b T_a^-1 T_meas^-1), whitened by its sigmas.

#include <ceres/autodiff_cost_function.h>
#include <ceres/numeric_diff_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/bundle_adjustment.hpp"
#include "homeward/perception/stereo_reprojection.hpp"
#include "left_se3_manifold.hpp"

namespace homeward::perception::ceres_reference {

template <typename T>
void project(const Eigen::Matrix<T, 3, 1>& p_cam, const StereoMeasurement& m, const StereoCamera& c,
             T* r) {
  if (p_cam.z() <= T(1e-3)) {
    r[0] = r[1] = r[2] = T(1e3);
    return;
  }
  const T inv_z = T(1.0) / p_cam.z();
  r[0] = (T(c.fx) * p_cam.x() * inv_z + T(c.cx) - T(m.u)) / T(m.sigma_px);
  r[1] = (T(c.fy) * p_cam.y() * inv_z + T(c.cy) - T(m.v)) / T(m.sigma_px);
  r[2] = m.has_right ? (T(c.fx) * (p_cam.x() - T(c.baseline_m)) * inv_z + T(c.cx) - T(m.u_right)) /
                           T(m.sigma_px)
                     : T(0.0);
}

template <typename T>
Eigen::Matrix<T, 3, 1> transform_point(const T* pose, const Eigen::Matrix<T, 3, 1>& p) {
  const Eigen::Quaternion<T> q(pose[3], pose[0], pose[1], pose[2]);
  return q * p + Eigen::Matrix<T, 3, 1>(pose[4], pose[5], pose[6]);
}

/// A landmark (a parameter block of 3, in the window's first frame) seen from a pose.
struct ReprojectionResidual {
  StereoMeasurement m;
  StereoCamera calibration;

  template <typename T>
  bool operator()(const T* pose, const T* point, T* r) const {
    project<T>(transform_point(pose, Eigen::Matrix<T, 3, 1>(point[0], point[1], point[2])), m,
               calibration, r);
    return true;
  }

  static ceres::CostFunction* create(const StereoMeasurement& m, const StereoCamera& c) {
    return new ceres::AutoDiffCostFunction<ReprojectionResidual, 3, kPoseAmbient, 3>(
        new ReprojectionResidual{m, c});
  }
};

/// A fixed landmark seen from the pose being refined.
struct FixedPointReprojectionResidual {
  Eigen::Vector3d p_ref;
  StereoMeasurement m;
  StereoCamera calibration;

  template <typename T>
  bool operator()(const T* pose, T* r) const {
    project<T>(transform_point(pose, p_ref.cast<T>().eval()), m, calibration, r);
    return true;
  }

  static ceres::CostFunction* create(const Eigen::Vector3d& p_ref, const StereoMeasurement& m,
                                     const StereoCamera& c) {
    return new ceres::AutoDiffCostFunction<FixedPointReprojectionResidual, 3, kPoseAmbient>(
        new FixedPointReprojectionResidual{p_ref, m, c});
  }
};

/// RelativePosePrior between two pose blocks, differentiated numerically (a templated SE(3) log
/// would be a second implementation of homeward's, which se3's property tests already hold).
struct PriorResidual {
  RelativePosePrior prior;

  bool operator()(const double* pose_a, const double* pose_b, double* r) const {
    const Transform T_b_a = pose_from_block(pose_b) * pose_from_block(pose_a).inverse();
    const Vector6d e = (T_b_a * prior.T_b_a.inverse()).log();
    for (int i = 0; i < 3; ++i) {
      r[i] = e[i] / prior.sigma_translation_m;
      r[i + 3] = e[i + 3] / prior.sigma_rotation_rad;
    }
    return true;
  }

  static ceres::CostFunction* create(const RelativePosePrior& prior) {
    return new ceres::NumericDiffCostFunction<PriorResidual, ceres::CENTRAL, 6, kPoseAmbient,
                                              kPoseAmbient>(new PriorResidual{prior});
  }
};

}  // namespace homeward::perception::ceres_reference
