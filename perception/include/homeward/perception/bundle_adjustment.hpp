#pragma once
// Stereo bundle adjustment by Levenberg-Marquardt with the Schur complement (Triggs et al.,
// "Bundle Adjustment - A Modern Synthesis", 2000, section 6.1; Hartley and Zisserman, appendix
// A6.3): the normal equations [U W; W^T V] [d_c; d_p] = -[g_c; g_p] are reduced to the poses,
// (U - W V^-1 W^T) d_c = -(g_c - W V^-1 g_p), since V is block diagonal (one 3x3 block per
// landmark). With a window of at most a few dozen poses the reduced system is a small dense
// matrix, so the whole solve is a few fixed-size Eigen loops over the observations: a general
// solver's per-problem set-up (residual blocks, orderings, a sparse Schur eliminator) cost
// several times the arithmetic on the windows homeward refines.
//
// Poses are T_k_0 (keyframe k from the window's first frame); pose 0 is fixed (the gauge) and
// the others are updated on the left, T <- exp(delta^) T (Barfoot 2017, section 7.1.9).
// Landmarks p_j live in frame 0 and are updated additively. The observation cost is the Cauchy
// loss 1/2 c^2 log(1 + |r|^2 / c^2) of the whitened stereo reprojection error
// (stereo_reprojection.hpp), minimised by iteratively reweighted least squares (weight
// 1 / (1 + |r|^2 / c^2)); a relative-pose prior is a plain quadratic on
// e = log(T_b_0 T_a_0^-1 T_meas^-1).

#include <vector>

#include <Eigen/Core>

#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/stereo_reprojection.hpp"

namespace homeward::perception {

struct BundleObservation {
  int pose = 0;   // index into T_k_0; 0 is the fixed first keyframe
  int point = 0;  // index into points
  StereoMeasurement measurement;
};

/// A relative-pose measurement T_b_a between two poses, with its standard deviations.
struct RelativePosePrior {
  int a = 0;
  int b = 1;
  Transform T_b_a;
  double sigma_translation_m = 0.03;
  double sigma_rotation_rad = 0.01;
};

struct BundleProblem {
  std::vector<Transform> T_k_0;         // T_k_0[0] is held fixed
  std::vector<Eigen::Vector3d> points;  // p_j in frame 0
  std::vector<BundleObservation> observations;
  std::vector<RelativePosePrior> priors;
};

/// Which solver minimises the window: the hand-written Schur-complement Levenberg-Marquardt
/// below (the default: several times faster on homeward's windows) or Ceres, the reference
/// (ceres_reference.hpp; present where the build found Ceres).
enum class BundleSolver { kSchur, kCeres };

struct BundleOptions {
  BundleSolver solver = BundleSolver::kSchur;
  int max_iterations = 8;            // linear solves, accepted or not (as Ceres counts them)
  double cauchy_scale = 2.0;         // in whitened units (sigmas)
  double function_tolerance = 1e-6;  // stop when a step lowers the cost by less than this share
};

struct BundleSummary {
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
  int accepted_steps = 0;
  bool usable = false;  // the problem was well formed and the final state is finite
};

/// At least two poses, and every index of an observation or a prior in range (a prior between
/// two different poses). The solvers refuse any other problem.
bool bundle_problem_well_formed(const BundleProblem& problem);

/// Refines problem.T_k_0[1..] and problem.points in place with options.solver. Pure: no
/// threads, no I/O.
BundleSummary solve_bundle_adjustment(BundleProblem& problem, const StereoCamera& calibration,
                                      const BundleOptions& options);

/// The hand-written solver, whichever options.solver names.
BundleSummary solve_bundle_adjustment_schur(BundleProblem& problem, const StereoCamera& calibration,
                                            const BundleOptions& options);

/// The marginal covariance of the free poses T_k_0[1..] (6 (K - 1) square, on the left
/// perturbations, in the order of the poses) at the problem's current state: the inverse of the
/// reduced camera system U - W V^-1 W^T of the reweighted Gauss-Newton Hessian, which is the
/// pose block of the full inverse (Triggs et al. 2000, section 6.1). Empty when the problem is
/// malformed or the system is not positive definite (a pose its observations do not fix).
Eigen::MatrixXd bundle_pose_covariance(const BundleProblem& problem,
                                       const StereoCamera& calibration, double cauchy_scale);

/// The robust cost that solve_bundle_adjustment minimises, for tests and diagnostics.
double bundle_cost(const BundleProblem& problem, const StereoCamera& calibration,
                   double cauchy_scale);

}  // namespace homeward::perception
