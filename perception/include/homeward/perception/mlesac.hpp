#pragma once
// MLESAC (Torr and Zisserman, "MLESAC: A New Robust Estimator with Application to Estimating
// Image Geometry", CVIU 2000) for the rigid transform between two sets of 3D landmarks, over
// minimal sets of 3 correspondences.
//
// Each hypothesis T_a_b (from 3 correspondences by the closed-form least-squares fit of Arun,
// Huang and Blostein 1987) is scored by the negative log-likelihood of all residuals under a
// mixture of a Gaussian for inliers and a uniform density for outliers:
//   -sum_i log(gamma N(e_i; 0, I) + (1 - gamma) / v),
// with e_i the residual p_a - T p_b whitened by the two landmarks' covariances, v the volume
// of the whitened space outliers spread over, and the mixing weight gamma estimated by a few
// EM steps per hypothesis. The best hypothesis is refitted on its inliers. The covariances are
// combined as Sigma_a + Sigma_b, without rotating Sigma_b: between the close views VO and
// localization compare, the rotation changes the combined shape little, and the information
// matrices can then be computed once.

#include <random>
#include <vector>

#include <Eigen/Core>

#include "homeward/common/config.hpp"
#include "homeward/common/se3.hpp"

namespace homeward::perception {

struct Correspondence {
  Eigen::Vector3d p_a;
  Eigen::Vector3d p_b;
  Eigen::Matrix3d cov;  // Sigma_a + Sigma_b
};

struct MlesacConfig {
  int min_iterations = 60;
  int max_iterations = 300;
  double confidence = 0.999;
  double outlier_extent = 60.0;  // side of the whitened box outliers spread over
  int em_iterations = 4;
  double min_sample_spread_m = 0.1;  // reject degenerate minimal sets

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct MlesacResult {
  bool ok = false;
  Transform T_a_b;
  std::vector<int> inliers;
  double negative_log_likelihood = 0.0;
  double inlier_fraction = 0.0;  // gamma
  int iterations = 0;
};

/// Least-squares rigid transform with p_a = T p_b over the given correspondences.
Transform fit_rigid(const std::vector<Correspondence>& c, const std::vector<int>& indices);

MlesacResult mlesac(const std::vector<Correspondence>& correspondences, const MlesacConfig& config,
                    std::mt19937& rng);

}  // namespace homeward::perception
