// The pose refiner by Ceres: the reference refine_pose_analytic is held to
// (ceres_reference.hpp).

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "homeward/perception/ceres_reference.hpp"
#include "left_se3_manifold.hpp"
#include "stereo_residuals.hpp"

namespace homeward::perception {

namespace {

// ceres::Covariance in the manifold's tangent space, which is homeward's left perturbation of
// T_cur_ref; identity (as refine_pose_analytic) when the Hessian is singular.
Matrix6d tangent_covariance(ceres::Problem& problem, const double* pose) {
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
  const std::vector<std::pair<const double*, const double*>> blocks{{pose, pose}};
  if (!covariance.Compute(blocks, &problem) ||
      !covariance.GetCovarianceBlockInTangentSpace(pose, pose, C.data())) {
    return Matrix6d::Identity();
  }
  return C;
}

}  // namespace

RefineResult refine_pose_ceres(const Transform& initial, const std::vector<StereoObservation>& obs,
                               const StereoCamera& cal, const RefineConfig& cfg,
                               bool want_covariance) {
  RefineResult out;
  if (obs.size() < 3) {
    return out;
  }
  double pose[ceres_reference::kPoseAmbient];
  ceres_reference::pose_to_block(initial, pose);
  ceres::CauchyLoss loss(cfg.cauchy_scale);
  ceres_reference::LeftSe3Manifold manifold;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddParameterBlock(pose, ceres_reference::kPoseAmbient, &manifold);
  for (const auto& o : obs) {
    const StereoMeasurement m{o.u, o.v, o.u_right, o.sigma_px, o.has_right};
    problem.AddResidualBlock(
        ceres_reference::FixedPointReprojectionResidual::create(o.p_ref, m, cal), &loss, pose);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = cfg.max_iterations;
  solver.function_tolerance = cfg.function_tolerance;
  solver.gradient_tolerance = 1e-16;  // convergence by the cost alone, as refine_pose_analytic
  solver.parameter_tolerance = 1e-16;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  out.T_cur_ref = ceres_reference::pose_from_block(pose);
  out.final_cost = summary.final_cost;
  for (const auto& o : obs) {
    if (reprojection_error(out.T_cur_ref, o, cal) <= cfg.inlier_threshold) {
      ++out.inliers;
    }
  }
  out.ok = summary.IsSolutionUsable();
  if (want_covariance) {
    out.covariance = tangent_covariance(problem, pose);
  }
  return out;
}

}  // namespace homeward::perception
