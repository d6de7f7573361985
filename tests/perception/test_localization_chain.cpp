// The localisation chain: trunk search forwards and in reverse along the route, composition of
// the chain, behaviour after failures, and the leaf velocity.

#include <gtest/gtest.h>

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

// The leaf `ahead` metres further along the route than the twig (which sits at the branch).
Transform leaf_ahead(double ahead) {
  return Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -ahead));
}

TEST(LocalizationChain, TrunkFollowsTheLeafForwards) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(5, Transform(), 0);
  chain.update_leaf(leaf_ahead(3.2), kNsPerSecond);
  EXPECT_EQ(chain.trunk(), 7u) << "vertex 7 is 0.8 m from the leaf, vertex 6 1.2 m";
  // T_leaf_trunk: the trunk (vertex 7) is 0.8 m ahead of the leaf.
  EXPECT_NEAR(chain.T_leaf_trunk().r().z(), 0.8, 1e-9);
}

TEST(LocalizationChain, TrunkFollowsTheLeafInReverse) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(15, Transform(), 0);
  double along = 0.0;
  for (int i = 1; i <= 10; ++i) {
    along -= 1.05;  // flying the route backwards
    chain.update_leaf(leaf_ahead(along), i * kNsPerSecond / 10);
  }
  // 10.5 m behind vertex 15: closest is vertex 10 (10 m behind it) rather than 9 (12 m).
  EXPECT_EQ(chain.trunk(), 10u);
  EXPECT_NEAR(chain.T_leaf_trunk().r().z(), 0.5, 1e-9);
}

TEST(LocalizationChain, ComposesTwigBranchAndTrunk) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(3, Transform(), 0);
  // A localisation of the twig against vertex 4: the twig is 0.5 m to the side of it.
  const Transform T_twig_branch = Transform::exp((Vector6d() << 0.5, 0, 0, 0, 0.05, 0).finished());
  chain.localised(4, T_twig_branch, Matrix6d::Identity() * 0.01);
  EXPECT_EQ(chain.branch(), 4u);
  chain.update_leaf(leaf_ahead(0.3), kNsPerSecond);
  const Transform expected = leaf_ahead(0.3) * T_twig_branch * *g.chain_transform(4, chain.trunk());
  EXPECT_LT((chain.T_leaf_trunk().matrix() - expected.matrix()).norm(), 1e-9);
  EXPECT_TRUE(chain.localized());
}

TEST(LocalizationChain, DeadReckonsAndCountsFailuresUntilTheNextLocalisation) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(2, Transform(), 0);
  chain.update_leaf(leaf_ahead(1.0), 1);
  chain.new_twig(leaf_ahead(1.0));  // a new live keyframe where the leaf is
  chain.localisation_failed();
  chain.localisation_failed();
  EXPECT_FALSE(chain.localized());
  EXPECT_EQ(chain.consecutive_failures(), 2u);
  // Still dead-reckoning on VO: 1 m ahead of vertex 2, plus 1.5 m more.
  chain.update_leaf(leaf_ahead(1.5), 2);
  EXPECT_EQ(chain.trunk(), 3u);  // 2.5 m ahead of vertex 2: vertex 3 at 2 m is 0.5 m away
  chain.localised(3, leaf_ahead(-0.4), Matrix6d::Identity());
  EXPECT_TRUE(chain.localized());
  EXPECT_EQ(chain.consecutive_failures(), 0u);
}

TEST(LocalizationChain, LeafVelocityFromAConstantVelocityFit) {
  const PoseGraph g = route();
  LocalizationChain chain(g, ChainConfig{});
  chain.initialise(0, Transform(), 0);
  for (int i = 1; i <= 10; ++i) {
    chain.update_leaf(leaf_ahead(0.2 * i), i * kNsPerSecond / 10);  // 2 m/s along z
  }
  const Eigen::Vector3d v = chain.leaf_velocity_in_trunk();
  EXPECT_NEAR(v.z(), 2.0, 1e-9);
  EXPECT_NEAR(v.x(), 0.0, 1e-9);
}

}  // namespace
}  // namespace homeward::perception
