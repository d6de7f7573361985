// The localization chain: trunk search forwards and in reverse along the route, composition of
// the chain, behaviour after failures, the leaf velocity, and the covariance that travels with
// T_leaf_trunk (checked against sampling).

#include <gtest/gtest.h>

#include <random>

#include "homeward/common/clock.hpp"
#include "homeward/perception/localization_chain.hpp"

namespace homeward::perception {
namespace {

// A straight route of 21 vertices 2 m apart along the camera's z (forward).
PoseGraph route() {
  PoseGraph g;
  for (uint64_t i = 0; i <= 20; ++i) {
    Vertex v;
    v.id = i;
    g.add_vertex(v);
    if (i > 0) {
      Edge e;
      e.from = i - 1;
      e.to = i;
      e.T_to_from = Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -2.0));
      g.add_edge(e);
    }
  }
  return g;
}

const Matrix6d kExact = Matrix6d::Zero();

// The leaf `ahead` metres further along the route than the twig (which sits at the branch).
Transform leaf_ahead(double ahead) {
  return Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -ahead));
}

TEST(LocalizationChain, TrunkFollowsTheLeafForwards) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(5, Transform(), kExact, 0);
  chain.update_leaf(leaf_ahead(3.2), kExact, kNsPerSecond);
  EXPECT_EQ(chain.trunk(), 7u) << "vertex 7 is 0.8 m from the leaf, vertex 6 1.2 m";
  // T_leaf_trunk: the trunk (vertex 7) is 0.8 m ahead of the leaf.
  EXPECT_NEAR(chain.T_leaf_trunk().r().z(), 0.8, 1e-9);
}

TEST(LocalizationChain, TrunkFollowsTheLeafInReverse) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(15, Transform(), kExact, 0);
  double along = 0.0;
  for (int i = 1; i <= 10; ++i) {
    along -= 1.05;  // flying the route backwards
    chain.update_leaf(leaf_ahead(along), kExact, i * kNsPerSecond / 10);
  }
  // 10.5 m behind vertex 15: closest is vertex 10 (10 m behind it) rather than 9 (12 m).
  EXPECT_EQ(chain.trunk(), 10u);
  EXPECT_NEAR(chain.T_leaf_trunk().r().z(), 0.5, 1e-9);
}

TEST(LocalizationChain, ComposesTwigBranchAndTrunk) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(3, Transform(), kExact, 0);
  // A localization of the twig against vertex 4: the twig is 0.5 m to the side of it.
  const Transform T_twig_branch = Transform::exp((Vector6d() << 0.5, 0, 0, 0, 0.05, 0).finished());
  chain.localized(4, T_twig_branch, Matrix6d::Identity() * 0.01);
  EXPECT_EQ(chain.branch(), 4u);
  chain.update_leaf(leaf_ahead(0.3), kExact, kNsPerSecond);
  const Transform expected = leaf_ahead(0.3) * T_twig_branch * *g.chain_transform(4, chain.trunk());
  EXPECT_LT((chain.T_leaf_trunk().matrix() - expected.matrix()).norm(), 1e-9);
  EXPECT_TRUE(chain.localized());
}

TEST(LocalizationChain, DeadReckonsAndCountsFailuresUntilTheNextLocalization) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(2, Transform(), kExact, 0);
  chain.update_leaf(leaf_ahead(1.0), kExact, 1);
  chain.new_twig(leaf_ahead(1.0), kExact);  // a new live keyframe where the leaf is
  chain.localization_failed();
  chain.localization_failed();
  EXPECT_FALSE(chain.localized());
  EXPECT_EQ(chain.consecutive_failures(), 2u);
  // Still dead-reckoning on VO: 1 m ahead of vertex 2, plus 1.5 m more.
  chain.update_leaf(leaf_ahead(1.5), kExact, 2);
  EXPECT_EQ(chain.trunk(), 3u);  // 2.5 m ahead of vertex 2: vertex 3 at 2 m is 0.5 m away
  chain.localized(3, leaf_ahead(-0.4), Matrix6d::Identity());
  EXPECT_TRUE(chain.localized());
  EXPECT_EQ(chain.consecutive_failures(), 0u);
}

TEST(LocalizationChain, LeafVelocityFromAConstantVelocityFit) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(0, Transform(), kExact, 0);
  for (int i = 1; i <= 10; ++i) {
    chain.update_leaf(leaf_ahead(0.2 * i), kExact, i * kNsPerSecond / 10);  // 2 m/s along z
  }
  const Eigen::Vector3d v = chain.leaf_velocity_in_trunk();
  EXPECT_NEAR(v.z(), 2.0, 1e-9);
  EXPECT_NEAR(v.x(), 0.0, 1e-9);
}

// Sigma(T_leaf_trunk) against the spread of sampled chains: perturb the localization and the
// VO estimate by draws from their covariances (left perturbations) and compare.
TEST(LocalizationChain, CovarianceOfTheLeafMatchesSampledChains) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  Vector6d loc_sigma, vo_sigma;
  loc_sigma << 0.05, 0.05, 0.1, 0.01, 0.02, 0.01;
  vo_sigma << 0.02, 0.02, 0.03, 0.004, 0.004, 0.004;
  const Matrix6d cov_loc = loc_sigma.cwiseAbs2().asDiagonal();
  const Matrix6d cov_vo = vo_sigma.cwiseAbs2().asDiagonal();
  const Transform T_twig_branch(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).matrix(),
                                Eigen::Vector3d(0.5, 0.0, -1.0));
  const Transform T_leaf_twig(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).matrix(),
                              Eigen::Vector3d(0.2, 0.1, -6.0));
  chain.initialise(0, T_twig_branch, cov_loc, 0);
  chain.update_leaf(T_leaf_twig, cov_vo, 1);
  const Matrix6d predicted = chain.covariance();
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d sampled = Matrix6d::Zero();
  const int samples = 20000;
  const Transform T_mean = T_leaf_twig * T_twig_branch;
  for (int k = 0; k < samples; ++k) {
    Vector6d a, b;
    for (int i = 0; i < 6; ++i) {
      a[i] = loc_sigma[i] * n(rng);
      b[i] = vo_sigma[i] * n(rng);
    }
    const Transform T = Transform::exp(b) * T_leaf_twig * Transform::exp(a) * T_twig_branch;
    const Vector6d xi = (T * T_mean.inverse()).log();
    sampled += xi * xi.transpose() / samples;
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(std::sqrt(sampled(i, i)), std::sqrt(predicted(i, i)),
                0.05 * std::sqrt(predicted(i, i)))
        << "axis " << i;
  }
  // The 6 m lever arm turns the localization's 0.02 rad about y into about 0.12 m along x.
  EXPECT_GT(std::sqrt(predicted(0, 0)), 0.12);
}

// While dead-reckoning each new twig adds VO's edge covariance; a localization resets it.
TEST(LocalizationChain, CovarianceGrowsWhileDeadReckoningAndShrinksOnALocalization) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  const Matrix6d cov_loc = Matrix6d::Identity() * 1e-4;
  const Matrix6d cov_edge = Matrix6d::Identity() * 4e-4;
  chain.initialise(0, Transform(), cov_loc, 0);
  double last = chain.covariance().topLeftCorner<3, 3>().trace();
  for (int k = 1; k <= 10; ++k) {
    chain.new_twig(leaf_ahead(1.0), cov_edge);
    chain.update_leaf(Transform(), kExact, k);
    chain.localization_failed();
    const double now = chain.covariance().topLeftCorner<3, 3>().trace();
    EXPECT_GT(now, last) << "after " << k << " dead-reckoned keyframes";
    last = now;
  }
  chain.localized(chain.trunk(), Transform(), cov_loc);
  const double position_trace = chain.covariance().topLeftCorner<3, 3>().trace();
  EXPECT_NEAR(position_trace, 3e-4, 1e-12);
}

}  // namespace
}  // namespace homeward::perception
