// The path follower's equations against values computed by hand.

#include <gtest/gtest.h>

#include <cmath>

#include "homeward/control_rt/path_follower.hpp"

namespace homeward::control {
namespace {

constexpr double g = PathFollower::kGravity;

PathFollowerConfig unit_gains() {
  PathFollowerConfig c;
  c.speed_mps = 2.0;
  c.zeta_theta = 1.0;
  c.tau_theta = 2.0;
  c.zeta_z = 0.5;
  c.tau_z = 2.0;
  c.tau_psi = 4.0;
  c.max_tilt_rad = 1.0;
  c.max_climb_rate_mps = 10.0;
  c.max_yaw_rate_rad_s = 10.0;
  return c;
}

FollowInput straight(double next_x) {
  FollowInput in;
  in.window[0] = Eigen::Vector3d(next_x, 0, 0);
  in.window_count = 1;
  in.distance_to_start_m = 1000.0;
  return in;
}

TEST(PathFollower, ReferenceIsTheProjectionOntoTheSegment) {
  PathFollower f(unit_gains());
  FollowInput in = straight(10.0);
  in.p_leaf = Eigen::Vector3d(3.0, 1.0, 0.5);
  const auto out = f.follow(in);
  EXPECT_TRUE(out.p_ref.isApprox(Eigen::Vector3d(3.0, 0.0, 0.0)));
  EXPECT_TRUE(out.v_ref.isApprox(Eigen::Vector3d(2.0, 0.0, 0.0)));
  EXPECT_NEAR(out.cross_track_m, std::sqrt(1.0 + 0.25), 1e-12);
}

TEST(PathFollower, ProjectionIsNormalisedOnADiagonalSegment) {
  // The paper prints p_ref = (p . n) n; with u = n/|n| it is (p . u) u.
  PathFollower f(unit_gains());
  FollowInput in = straight(0.0);
  in.window[0] = Eigen::Vector3d(6.0, 8.0, 0.0);  // |n| = 10
  in.p_leaf = Eigen::Vector3d(5.0, 0.0, 0.0);     // p . u = 3
  const auto out = f.follow(in);
  EXPECT_TRUE(out.p_ref.isApprox(Eigen::Vector3d(1.8, 2.4, 0.0)));
}

TEST(PathFollower, ReferenceIsClampedToTheSegment) {
  PathFollower f(unit_gains());
  FollowInput in = straight(10.0);
  in.p_leaf = Eigen::Vector3d(-4.0, 0.0, 0.0);
  EXPECT_TRUE(f.follow(in).p_ref.isApprox(Eigen::Vector3d::Zero()));
  in.p_leaf = Eigen::Vector3d(14.0, 1.0, 0.0);
  EXPECT_TRUE(f.follow(in).p_ref.isApprox(Eigen::Vector3d(10.0, 0.0, 0.0)));
}

TEST(PathFollower, LateralPdAndFeedbackLinearisationByHand) {
  PathFollower f(unit_gains());
  FollowInput in = straight(10.0);
  in.p_leaf = Eigen::Vector3d(2.0, 1.0, 0.0);
  in.v_leaf = Eigen::Vector3d(1.0, 0.5, 0.0);
  in.psi = 0.0;
  const auto out = f.follow(in);
  // e_p = (0, -1), e_v = (2 - 1, 0 - 0.5) = (1, -0.5); tau = 2, zeta = 1:
  // a = e_p / 4 + (2 * 1 / 2) e_v = (0, -0.25) + (1, -0.5) = (1, -0.75)
  EXPECT_NEAR(out.accel.x(), 1.0, 1e-12);
  EXPECT_NEAR(out.accel.y(), -0.75, 1e-12);
  EXPECT_NEAR(out.pitch_rad, std::asin(1.0 / g), 1e-12);
  EXPECT_NEAR(out.roll_rad, -std::asin(-0.75 / g), 1e-12);
}

TEST(PathFollower, TiltRotatesWithTheYawError) {
  PathFollower f(unit_gains());
  FollowInput in = straight(10.0);
  in.p_leaf = Eigen::Vector3d(2.0, 1.0, 0.0);
  in.v_leaf = Eigen::Vector3d(1.0, 0.5, 0.0);
  in.psi = 0.3;
  const auto out = f.follow(in);
  const double ax = 1.0, ay = -0.75, c = std::cos(0.3), s = std::sin(0.3);
  EXPECT_NEAR(out.pitch_rad, std::asin(ax / g * c + ay / g * s), 1e-12);
  EXPECT_NEAR(out.roll_rad, -std::asin(-ax / g * s + ay / g * c), 1e-12);
  EXPECT_NEAR(out.yaw_rate_rad_s, -0.3 / 4.0, 1e-12);
}

TEST(PathFollower, VerticalLawAsPrinted) {
  PathFollower f(unit_gains());
  FollowInput in = straight(10.0);
  in.p_leaf = Eigen::Vector3d(0.0, 0.0, -1.0);  // 1 m below the path
  in.v_leaf = Eigen::Vector3d(0.0, 0.0, 0.4);
  // zdot = (2 * 0.5 / 2)(0 - (-1)) + (1 / 4)(0 - 0.4) = 0.5 - 0.1
  EXPECT_NEAR(f.follow(in).climb_rate_mps, 0.4, 1e-12);
  PathFollowerConfig offset = unit_gains();
  offset.altitude_offset_m = 6.0;
  PathFollower up(offset);
  EXPECT_NEAR(up.follow(in).climb_rate_mps, 0.5 * 7.0 - 0.1, 1e-12);
}

TEST(PathFollower, CommandsSaturate) {
  PathFollowerConfig c = unit_gains();
  c.max_tilt_rad = 0.2;
  c.max_climb_rate_mps = 1.0;
  c.max_yaw_rate_rad_s = 0.1;
  PathFollower f(c);
  FollowInput in = straight(10.0);
  in.p_leaf = Eigen::Vector3d(0.0, 50.0, -20.0);
  in.psi = 3.0;
  const auto out = f.follow(in);
  EXPECT_TRUE(out.saturated);
  EXPECT_LE(std::abs(out.roll_rad), 0.2 + 1e-12);
  EXPECT_LE(std::abs(out.pitch_rad), 0.2 + 1e-12);
  EXPECT_NEAR(out.climb_rate_mps, 1.0, 1e-12);
  EXPECT_NEAR(out.yaw_rate_rad_s, -0.1, 1e-12);
}

TEST(PathFollower, SlowsDownToStopAtTheStartOfTheRoute) {
  PathFollowerConfig c = unit_gains();
  c.arrival_decel_mps2 = 0.5;
  PathFollower f(c);
  FollowInput in = straight(10.0);
  in.distance_to_start_m = 3.0;
  in.p_leaf = Eigen::Vector3d(2.0, 0.0, 0.0);  // 1 m left to go
  EXPECT_NEAR(f.follow(in).speed_mps, std::sqrt(2.0 * 0.5 * 1.0), 1e-12);
}

TEST(PathFollower, CurvatureAwareSlowsBeforeASharpTurnAndFeedsTheTurnForward) {
  PathFollowerConfig c = unit_gains();
  c.mode = "curvature";
  c.speed_mps = 8.0;
  c.blend_m = 4.0;
  c.max_lateral_accel_mps2 = 2.0;
  c.corner_decel_mps2 = 3.0;
  PathFollower f(c);
  FollowInput in = straight(20.0);
  in.window[1] = Eigen::Vector3d(20.0, 20.0, 0.0);  // a 90 degree turn to the left at x = 20
  in.window_count = 2;
  // Far from the corner: full speed; R = 4 / tan(45 deg) = 4 m, v_corner = sqrt(8).
  in.p_leaf = Eigen::Vector3d(0.0, 0.0, 0.0);
  EXPECT_NEAR(f.follow(in).speed_mps, 8.0, 1e-9);
  in.p_leaf = Eigen::Vector3d(14.0, 0.0, 0.0);  // 6 m to the corner, 2 m before the blend
  EXPECT_NEAR(f.follow(in).speed_mps, std::sqrt(8.0 + 2.0 * 3.0 * 2.0), 1e-9);
  in.p_leaf = Eigen::Vector3d(18.0, 0.0, 0.0);  // inside the blend
  const auto inside = f.follow(in);
  EXPECT_NEAR(inside.speed_mps, std::sqrt(8.0), 1e-6);
  EXPECT_GT(inside.accel.y(), 0.0) << "centripetal feed-forward towards the inside (left)";
  // The paper's follower has none of this.
  PathFollower paper(unit_gains());
  EXPECT_NEAR(paper.follow(in).accel.y(), 0.0, 1e-12);
}

}  // namespace
}  // namespace homeward::control
