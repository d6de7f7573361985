#pragma once
// Ceres Solver as the reference for homeward's hand-written estimators: the same problems (the
// windowed bundle adjustment's BundleProblem, the pose refiner's observations), the same
// residuals, loss, priors and gauge, minimised by Ceres's Levenberg-Marquardt with Jacobians
// that share nothing with the hand-written ones: the stereo reprojection error by automatic
// differentiation, the relative-pose prior by central differences of homeward's SE(3) log.
// Poses are Ceres parameter blocks [q_x q_y q_z q_w, r_x r_y r_z] (T = [C(q), r]) on a manifold
// whose update is homeward's left perturbation T <- exp(delta^) T, so that step lengths,
// tolerances and covariances are in the same coordinates as the hand-written solvers'.
//
// Selected by refinement.solver: ceres and vo.refine.solver: ceres; the tests hold the
// hand-written solvers to these (tests/perception/test_ceres_reference.cpp). Present where the
// build found Ceres (Debian's libceres-dev); elsewhere ceres_available() is false, the
// configuration refuses the choice, and the functions throw std::logic_error.

#include <vector>

#include <Eigen/Core>

#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/bundle_adjustment.hpp"
#include "homeward/perception/pose_refiner.hpp"

namespace homeward::perception {

/// Whether this build has Ceres.
bool ceres_available();

/// solve_bundle_adjustment by Ceres (DENSE_SCHUR, one thread): options.max_iterations is
/// Ceres's max_num_iterations and options.function_tolerance its function_tolerance.
BundleSummary solve_bundle_adjustment_ceres(BundleProblem& problem, const StereoCamera& calibration,
                                            const BundleOptions& options);

/// bundle_pose_covariance by ceres::Covariance (dense SVD: for tests and small windows), in the
/// same coordinates: the left perturbations of T_k_0[1..].
Eigen::MatrixXd bundle_pose_covariance_ceres(const BundleProblem& problem,
                                             const StereoCamera& calibration, double cauchy_scale);

/// refine_pose by Ceres, its covariance by ceres::Covariance in the tangent space.
RefineResult refine_pose_ceres(const Transform& T_cur_ref_initial,
                               const std::vector<StereoObservation>& observations,
                               const StereoCamera& calibration, const RefineConfig& config,
                               bool want_covariance);

}  // namespace homeward::perception
