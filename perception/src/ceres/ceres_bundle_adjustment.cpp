// The windowed bundle adjustment by Ceres: the reference solve_bundle_adjustment_schur is held
// to (ceres_reference.hpp).

#include <cmath>
#include <memory>
#include <stdexcept>

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "homeward/perception/ceres_reference.hpp"
#include "left_se3_manifold.hpp"
#include "stereo_residuals.hpp"

namespace homeward::perception {

namespace {

using ceres_reference::kPoseAmbient;

// The problem's state as Ceres parameter blocks, and the Ceres problem over them. The loss and
// the manifold are shared by every block, so the problem does not own them.
struct CeresWindow {
  std::vector<double> poses;   // kPoseAmbient per pose
  std::vector<double> points;  // 3 per landmark
  ceres::CauchyLoss loss;
  ceres_reference::LeftSe3Manifold manifold;
  std::unique_ptr<ceres::Problem> problem;

  double* pose(int k) { return poses.data() + kPoseAmbient * k; }
  double* point(int j) { return points.data() + 3 * j; }

  CeresWindow(const BundleProblem& bundle, const StereoCamera& calibration, double cauchy_scale)
      : loss(cauchy_scale) {
    ceres::Problem::Options options;
    options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(options);
    poses.resize(kPoseAmbient * bundle.T_k_0.size());
    points.resize(3 * bundle.points.size());
    for (std::size_t k = 0; k < bundle.T_k_0.size(); ++k) {
      ceres_reference::pose_to_block(bundle.T_k_0[k], pose(static_cast<int>(k)));
      problem->AddParameterBlock(pose(static_cast<int>(k)), kPoseAmbient, &manifold);
    }
    problem->SetParameterBlockConstant(pose(0));  // the gauge, as the hand-written solver's
    for (std::size_t j = 0; j < bundle.points.size(); ++j) {
      Eigen::Map<Eigen::Vector3d>(point(static_cast<int>(j))) = bundle.points[j];
    }
    for (const auto& o : bundle.observations) {
      problem->AddResidualBlock(
          ceres_reference::ReprojectionResidual::create(o.measurement, calibration), &loss,
          pose(o.pose), point(o.point));
    }
    for (const auto& prior : bundle.priors) {
      problem->AddResidualBlock(ceres_reference::PriorResidual::create(prior), nullptr,
                                pose(prior.a), pose(prior.b));
    }
  }

  void write_back(BundleProblem& bundle) {
    for (std::size_t k = 1; k < bundle.T_k_0.size(); ++k) {
      bundle.T_k_0[k] = ceres_reference::pose_from_block(pose(static_cast<int>(k)));
    }
    for (std::size_t j = 0; j < bundle.points.size(); ++j) {
      bundle.points[j] = Eigen::Map<const Eigen::Vector3d>(point(static_cast<int>(j)));
    }
  }
};

}  // namespace

bool ceres_available() { return true; }

BundleSummary solve_bundle_adjustment_ceres(BundleProblem& problem, const StereoCamera& calibration,
                                            const BundleOptions& options) {
  BundleSummary summary;
  if (!bundle_problem_well_formed(problem)) {
    return summary;
  }
  CeresWindow window(problem, calibration, options.cauchy_scale);
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  // Convergence by the cost alone, as the hand-written solver stops.
  solver.gradient_tolerance = 1e-16;
  solver.parameter_tolerance = 1e-16;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary result;
  ceres::Solve(solver, window.problem.get(), &result);
  window.write_back(problem);
  summary.initial_cost = result.initial_cost;
  summary.final_cost = result.final_cost;
  summary.iterations = result.num_successful_steps + result.num_unsuccessful_steps;
  summary.accepted_steps = result.num_successful_steps;
  summary.usable = result.IsSolutionUsable() && std::isfinite(result.final_cost);
  return summary;
}

Eigen::MatrixXd bundle_pose_covariance_ceres(const BundleProblem& problem,
                                             const StereoCamera& calibration, double cauchy_scale) {
  if (!bundle_problem_well_formed(problem)) {
    return {};
  }
  CeresWindow window(problem, calibration, cauchy_scale);
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  std::vector<const double*> blocks;
  for (std::size_t k = 1; k < problem.T_k_0.size(); ++k) {
    blocks.push_back(window.pose(static_cast<int>(k)));
  }
  if (!covariance.Compute(blocks, window.problem.get())) {
    return {};
  }
  const auto n = static_cast<Eigen::Index>(6 * blocks.size());
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(n, n);
  if (!covariance.GetCovarianceMatrixInTangentSpace(blocks, C.data())) {
    return {};
  }
  return C;
}

}  // namespace homeward::perception
