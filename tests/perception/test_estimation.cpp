// Perception's estimators on synthetic data with known answers: MLESAC under 50% outliers, the
// pose refinement from a perturbed start and its covariance against Monte Carlo, and triangulation
// covariances against Monte Carlo.

#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/mlesac.hpp"
#include "homeward/perception/pose_refiner.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {
namespace {

const StereoCamera kCal{350.0, 350.0, 335.5, 187.5, 0.12, 672, 376};

Transform known_motion() {
  return Transform::exp((Vector6d() << 0.4, -0.1, 1.2, 0.02, -0.05, 0.01).finished());
}

// A landmark seen in the current stereo pair, with pixel noise drawn from px.
StereoObservation observe(const Eigen::Vector3d& p_ref, const Transform& T_cur_ref, double sigma,
                          std::normal_distribution<double>& px, std::mt19937& rng) {
  const Eigen::Vector3d p = T_cur_ref * p_ref;
  StereoObservation o;
  o.p_ref = p_ref;
  o.u = kCal.fx * p.x() / p.z() + kCal.cx + px(rng);
  o.v = kCal.fy * p.y() / p.z() + kCal.cy + px(rng);
  o.u_right = kCal.fx * (p.x() - kCal.baseline_m) / p.z() + kCal.cx + px(rng);
  o.sigma_px = sigma;
  return o;
}

TEST(Mlesac, RecoversAKnownTransformWithHalfTheCorrespondencesWrong) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-8.0, 8.0), depth(3.0, 25.0), junk(-20.0, 20.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  const Transform T_a_b = known_motion();
  std::vector<Correspondence> c;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p_b(xy(rng), xy(rng), depth(rng));
    Eigen::Vector3d p_a = T_a_b * p_b + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (i % 2 == 1) {
      p_a = Eigen::Vector3d(junk(rng), junk(rng), depth(rng));  // an outlier
    }
    c.push_back(Correspondence{p_a, p_b, Eigen::Matrix3d::Identity() * 2.0 * 0.02 * 0.02});
  }
  MlesacConfig config;
  const auto r = mlesac(c, config, rng);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.T_a_b.inverse() * T_a_b).log().norm(), 5e-3);
  EXPECT_NEAR(r.inlier_fraction, 0.5, 0.05);
  int wrong = 0;
  for (int i : r.inliers) {
    wrong += i % 2;
  }
  EXPECT_EQ(wrong, 0) << "no outlier accepted as an inlier";
  EXPECT_GE(r.inliers.size(), 95u);
}

TEST(PoseRefiner, ConvergesFromAPerturbedStartUnderOutliers) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-6.0, 6.0), depth(4.0, 30.0), bad(-30.0, 30.0);
  std::normal_distribution<double> px(0.0, 0.5);
  const Transform T_cur_ref = known_motion();
  std::vector<StereoObservation> obs;
  for (int i = 0; i < 150; ++i) {
    StereoObservation o =
        observe(Eigen::Vector3d(xy(rng), xy(rng), depth(rng)), T_cur_ref, 0.5, px, rng);
    if (i % 10 == 0) {
      o.u += bad(rng);  // 10% gross outliers
      o.v += bad(rng);
    }
    obs.push_back(o);
  }
  const Transform start =
      Transform::exp((Vector6d() << 0.15, 0.1, -0.2, 0.03, 0.02, -0.03).finished()) * T_cur_ref;
  RefineConfig config;
  config.max_iterations = 50;
  const auto r = refine_pose(start, obs, kCal, config);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.T_cur_ref.inverse() * T_cur_ref).r().norm(), 0.05);
  EXPECT_LT((r.T_cur_ref.inverse() * T_cur_ref).rotation_angle(), 2e-3);
  EXPECT_GE(r.inliers, 130);
  // The covariance is positive definite and small for 135 good observations.
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(r.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(r.covariance(2, 2), 0.05 * 0.05);
}

TEST(PoseRefiner, CovarianceMatchesTheSpreadOfEstimatesOverNoise) {
  // The covariance the chain and the safety gate use must be the estimate's real spread: 200
  // draws of pixel noise on fixed landmarks, each refined from the truth, against the covariance
  // the refiner reports (in its left perturbation xi = [rho; phi]).
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> xy(-6.0, 6.0), depth(4.0, 30.0);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < 120; ++i) {
    landmarks.emplace_back(xy(rng), xy(rng), depth(rng));
  }
  const Transform T_cur_ref = known_motion();
  const double sigma = 0.5;
  std::normal_distribution<double> px(0.0, sigma);
  RefineConfig config;
  config.cauchy_scale = 1e3;  // Gaussian noise, no outliers: the least-squares covariance
  Matrix6d spread = Matrix6d::Zero();
  Matrix6d reported = Matrix6d::Zero();
  const int draws = 200;
  for (int k = 0; k < draws; ++k) {
    std::vector<StereoObservation> obs;
    for (const auto& p_ref : landmarks) {
      obs.push_back(observe(p_ref, T_cur_ref, sigma, px, rng));
    }
    const auto r = refine_pose(T_cur_ref, obs, kCal, config);
    ASSERT_TRUE(r.ok);
    const Vector6d xi = (r.T_cur_ref * T_cur_ref.inverse()).log();
    spread += xi * xi.transpose() / draws;
    reported += r.covariance / draws;
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(std::sqrt(reported(i, i)), std::sqrt(spread(i, i)), 0.15 * std::sqrt(spread(i, i)))
        << "axis " << i;
  }
}

TEST(Triangulation, CovarianceMatchesMonteCarlo) {
  std::mt19937 rng(11);
  const double sigma = 0.8;
  std::normal_distribution<double> n(0.0, sigma);
  // 1.4 m away: where first-order propagation holds (the disparity noise is 4% of d). At a few
  // pixels of disparity 1/d bends enough that the true spread is 15-20% wider: the far
  // landmarks of the paper's altitudes are triangulated from motion for that reason.
  const double u = 420.0, v = 150.0, d = 30.0;
  Eigen::Vector3d p;
  Eigen::Matrix3d cov;
  ASSERT_TRUE(triangulate(kCal, u, v, u - d, sigma, p, cov));
  EXPECT_NEAR(p.z(), kCal.fx * kCal.baseline_m / d, 1e-12);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d mc = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Vector3d> samples;
  for (int i = 0; i < 200000; ++i) {
    Eigen::Vector3d q;
    Eigen::Matrix3d unused;
    if (triangulate(kCal, u + n(rng), v + n(rng), u - d + n(rng), sigma, q, unused)) {
      samples.push_back(q);
      mean += q;
    }
  }
  mean /= static_cast<double>(samples.size());
  for (const auto& q : samples) {
    mc += (q - mean) * (q - mean).transpose();
  }
  mc /= static_cast<double>(samples.size() - 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(cov(i, i)), std::sqrt(mc(i, i)), 0.05 * std::sqrt(mc(i, i))) << i;
  }
  EXPECT_NEAR(cov(0, 2) / std::sqrt(cov(0, 0) * cov(2, 2)),
              mc(0, 2) / std::sqrt(mc(0, 0) * mc(2, 2)), 0.05);
}

TEST(Triangulation, RejectsNonPositiveDisparity) {
  Eigen::Vector3d p;
  Eigen::Matrix3d cov;
  EXPECT_FALSE(triangulate(kCal, 100.0, 100.0, 100.0, 1.0, p, cov));
  EXPECT_FALSE(triangulate(kCal, 100.0, 100.0, 101.0, 1.0, p, cov));
}

}  // namespace
}  // namespace homeward::perception
