// The Schur-complement Levenberg-Marquardt bundle adjustment and its stereo measurement model
// against what a user of the refined map relies on: the Jacobian is the derivative of the
// residual; exact data gives back the exact scene, the solution it stops at is a minimum of
// the robust cost (the gradient, taken by finite differences of the cost alone, vanishes), gross
// mismatches do not drag the poses, the first pose stays where it was (the gauge), a prior alone
// holds a pose at its measurement, and a malformed problem is refused rather than solved.

#include <gtest/gtest.h>

#include <random>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/bundle_adjustment.hpp"

namespace homeward::perception {
namespace {

const StereoCamera kCal{350.0, 350.0, 335.5, 187.5, 0.12, 672, 376};

TEST(StereoReprojection, AnalyticJacobianMatchesCentralDifferences) {
  // Points in front of the camera, some without a right-image measurement: every Jacobian entry
  // against a central difference of the residual (h = 1e-6; the residual is smooth there).
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    double p[3] = {4.0 * unit(rng), 2.0 * unit(rng), 12.0 + 5.0 * unit(rng)};
    const StereoMeasurement m{300.0, 200.0, 280.0, 0.7, trial % 5 != 0};
    double r[3], J[9];
    stereo_reprojection(p, m, kCal, r, J);
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-6, x0 = p[j];
      double rp[3], rm[3];
      p[j] = x0 + h;
      stereo_reprojection(p, m, kCal, rp, nullptr);
      p[j] = x0 - h;
      stereo_reprojection(p, m, kCal, rm, nullptr);
      p[j] = x0;
      for (int i = 0; i < 3; ++i) {
        const double numeric = (rp[i] - rm[i]) / (2.0 * h);
        EXPECT_NEAR(J[i * 3 + j], numeric, 1e-4 * (1.0 + std::abs(numeric)))
            << "row " << i << " column " << j << " trial " << trial;
      }
    }
  }
}

struct Scene {
  std::vector<Transform> T_truth;
  std::vector<Eigen::Vector3d> points_truth;
  BundleProblem problem;  // measurements from the truth, the state perturbed
};

// A camera moving 0.5 m forward per pose and turning slightly, observing points 4-12 m ahead;
// pixel noise of `noise_px` on the measurements, and the initial state perturbed by about 3 cm
// and 1 degree per pose and 5 cm per point.
Scene make_scene(int poses, double noise_px, std::mt19937& rng) {
  std::uniform_real_distribution<double> xy(-4.0, 4.0), depth(4.0, 12.0);
  std::normal_distribution<double> px(0.0, 1.0), n01(0.0, 1.0);
  Scene s;
  for (int k = 0; k < poses; ++k) {
    s.T_truth.push_back(Transform::exp((Vector6d() << 0, 0, -0.5 * k, 0, 0.01 * k, 0).finished()));
  }
  for (int j = 0; j < 150; ++j) {
    s.points_truth.emplace_back(xy(rng), xy(rng), depth(rng) + 0.5 * poses);
  }
  s.problem.T_k_0 = s.T_truth;
  for (int k = 1; k < poses; ++k) {
    const Vector6d d = (Vector6d() << 0.03 * n01(rng), 0.03 * n01(rng), 0.03 * n01(rng),
                        0.017 * n01(rng), 0.017 * n01(rng), 0.017 * n01(rng))
                           .finished();
    s.problem.T_k_0[static_cast<std::size_t>(k)] =
        Transform::exp(d) * s.T_truth[static_cast<std::size_t>(k)];
  }
  for (std::size_t j = 0; j < s.points_truth.size(); ++j) {
    s.problem.points.push_back(s.points_truth[j] +
                               0.05 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
    for (int k = 0; k < poses; ++k) {
      const Eigen::Vector3d p = s.T_truth[static_cast<std::size_t>(k)] * s.points_truth[j];
      StereoMeasurement m;
      m.u = kCal.fx * p.x() / p.z() + kCal.cx + noise_px * px(rng);
      m.v = kCal.fy * p.y() / p.z() + kCal.cy + noise_px * px(rng);
      m.u_right = kCal.fx * (p.x() - kCal.baseline_m) / p.z() + kCal.cx + noise_px * px(rng);
      m.sigma_px = 0.7;
      s.problem.observations.push_back({k, static_cast<int>(j), m});
    }
  }
  return s;
}

double pose_error_m(const Transform& a, const Transform& b) { return (a * b.inverse()).r().norm(); }

TEST(BundleAdjustment, ExactMeasurementsGiveBackTheScene) {
  std::mt19937 rng(1);
  Scene s = make_scene(6, 0.0, rng);
  BundleOptions options;
  options.max_iterations = 30;
  options.function_tolerance = 1e-12;
  const BundleSummary summary = solve_bundle_adjustment(s.problem, kCal, options);
  ASSERT_TRUE(summary.usable);
  EXPECT_LT(summary.final_cost, 1e-12 * summary.initial_cost + 1e-10);
  for (std::size_t k = 0; k < s.T_truth.size(); ++k) {
    EXPECT_LT(pose_error_m(s.problem.T_k_0[k], s.T_truth[k]), 1e-6) << "pose " << k;
  }
  for (std::size_t j = 0; j < s.points_truth.size(); ++j) {
    EXPECT_LT((s.problem.points[j] - s.points_truth[j]).norm(), 1e-5) << "point " << j;
  }
}

TEST(BundleAdjustment, StopsAtAMinimumOfTheRobustCost) {
  std::mt19937 rng(2);
  Scene s = make_scene(5, 0.5, rng);
  BundleOptions options;
  options.max_iterations = 50;
  options.function_tolerance = 1e-14;
  const double start = bundle_cost(s.problem, kCal, options.cauchy_scale);
  ASSERT_TRUE(solve_bundle_adjustment(s.problem, kCal, options).usable);
  const double at_solution = bundle_cost(s.problem, kCal, options.cauchy_scale);
  EXPECT_LT(at_solution, 0.5 * start);
  // Central differences of the cost alone along each pose's left perturbation and each point
  // coordinate: a first-order stationary point has a zero gradient.
  const double h = 1e-6;
  const auto slope = [&](const auto& perturb) {
    BundleProblem plus = s.problem, minus = s.problem;
    perturb(plus, h);
    perturb(minus, -h);
    return (bundle_cost(plus, kCal, 2.0) - bundle_cost(minus, kCal, 2.0)) / (2 * h);
  };
  for (std::size_t k = 1; k < s.problem.T_k_0.size(); ++k) {
    for (int i = 0; i < 6; ++i) {
      const double g = slope([&](BundleProblem& b, double step) {
        b.T_k_0[k] = Transform::exp(step * Vector6d::Unit(i)) * b.T_k_0[k];
      });
      EXPECT_LT(std::abs(g), 1e-2) << "pose " << k << " coordinate " << i;
    }
  }
  for (std::size_t j = 0; j < s.problem.points.size(); j += 10) {
    for (int i = 0; i < 3; ++i) {
      const double g = slope([&](BundleProblem& b, double step) { b.points[j][i] += step; });
      EXPECT_LT(std::abs(g), 1e-2) << "point " << j << " coordinate " << i;
    }
  }
}

// The worst pose error after solving, with one observation in ten replaced by a wrong match.
double worst_pose_error_m(bool mismatches, double cauchy_scale) {
  std::mt19937 rng(3);
  Scene s = make_scene(6, 0.5, rng);
  std::uniform_real_distribution<double> image(0.0, 600.0);
  for (std::size_t i = 0; mismatches && i < s.problem.observations.size(); i += 10) {
    auto& m = s.problem.observations[i].measurement;
    m.u = image(rng);
    m.v = image(rng);
    m.u_right = m.u - 5.0;
  }
  BundleOptions options;
  options.max_iterations = 20;
  options.cauchy_scale = cauchy_scale;
  EXPECT_TRUE(solve_bundle_adjustment(s.problem, kCal, options).usable);
  double worst = 0.0;
  for (std::size_t k = 1; k < s.T_truth.size(); ++k) {
    worst = std::max(worst, pose_error_m(s.problem.T_k_0[k], s.T_truth[k]));
  }
  return worst;
}

TEST(BundleAdjustment, GrossMismatchesDoNotDragThePoses) {
  const double clean = worst_pose_error_m(false, 2.0);
  const double robust = worst_pose_error_m(true, 2.0);
  const double quadratic = worst_pose_error_m(true, 1e6);  // the Cauchy loss all but switched off
  EXPECT_LT(robust, clean + 0.01) << "clean " << clean << " m";
  EXPECT_GT(quadratic, 3.0 * robust) << "quadratic " << quadratic << " m";
}

TEST(BundleAdjustment, TheFirstPoseIsTheGauge) {
  std::mt19937 rng(4);
  Scene s = make_scene(4, 0.5, rng);
  const Transform T_first =
      Transform::exp((Vector6d() << 0.2, 0.0, 0.1, 0.0, 0.05, 0.0).finished());
  s.problem.T_k_0[0] = T_first;  // not where the measurements put it: it must stay anyway
  ASSERT_TRUE(solve_bundle_adjustment(s.problem, kCal, BundleOptions{}).usable);
  EXPECT_EQ(s.problem.T_k_0[0].matrix(), T_first.matrix());
}

TEST(BundleAdjustment, APriorAloneHoldsAPoseAtItsMeasurement) {
  BundleProblem problem;
  problem.T_k_0 = {Transform(), Transform(),
                   Transform::exp((Vector6d() << 0.3, 0, 0, 0, 0, 0.1).finished())};
  const Transform T_1_0 = Transform::exp((Vector6d() << 0.0, 0.1, -1.0, 0.02, 0, 0).finished());
  const Transform T_2_1 = Transform::exp((Vector6d() << 0.1, 0.0, -1.0, 0, 0.03, 0).finished());
  problem.priors = {{0, 1, T_1_0, 0.03, 0.01}, {1, 2, T_2_1, 0.03, 0.01}};
  BundleOptions options;
  options.max_iterations = 20;
  options.function_tolerance = 1e-14;
  ASSERT_TRUE(solve_bundle_adjustment(problem, kCal, options).usable);
  EXPECT_LT(pose_error_m(problem.T_k_0[1], T_1_0), 1e-9);
  EXPECT_LT(pose_error_m(problem.T_k_0[2], T_2_1 * T_1_0), 1e-9);
  EXPECT_LT((problem.T_k_0[2] * (T_2_1 * T_1_0).inverse()).rotation_angle(), 1e-9);
}

TEST(BundleAdjustment, AMalformedProblemIsRefused) {
  std::mt19937 rng(5);
  Scene s = make_scene(3, 0.5, rng);
  s.problem.observations.back().point = static_cast<int>(s.problem.points.size());
  const auto before = s.problem.T_k_0;
  EXPECT_FALSE(solve_bundle_adjustment(s.problem, kCal, BundleOptions{}).usable);
  EXPECT_EQ(s.problem.T_k_0[1].matrix(), before[1].matrix());
}

}  // namespace
}  // namespace homeward::perception
