// The path follower's equations against values computed by hand.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "homeward/control_rt/path_follower.hpp"

namespace homeward::control {
namespace {

constexpr double g = PathFollower::kGravity;

PathFollowerConfig unit_gains() {
  PathFollowerConfig c;
  c.mode = "paper";
  c.integral_time_s = 0.0;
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

// A route with vertices 1 m apart: `straight` metres along x, a left turn of 90 degrees on a
// circle of radius R, then along y; the window is the 16 vertices after vertex `trunk`, in a
// frame with the trunk at its origin (the trunk vehicle frame, heading along x).
struct Route {
  std::vector<Eigen::Vector3d> points;
  FollowInput window_after(std::size_t trunk) const {
    FollowInput in;
    for (std::size_t i = trunk + 1; i < points.size() && in.window_count < 16; ++i) {
      in.window[in.window_count++] = points[i] - points[trunk];
    }
    in.distance_to_start_m = 1000.0;
    return in;
  }
};

Route left_turn(double straight, double R) {
  Route r;
  for (double x = 0.0; x < straight; x += 1.0) {
    r.points.emplace_back(x, 0.0, 0.0);
  }
  for (double a = 0.0; a < M_PI / 2; a += 1.0 / R) {
    r.points.emplace_back(straight + R * std::sin(a), R * (1.0 - std::cos(a)), 0.0);
  }
  for (double y = R; y < R + 20.0; y += 1.0) {
    r.points.emplace_back(straight + R, y, 0.0);
  }
  return r;
}

PathFollowerConfig curvature_gains() {
  PathFollowerConfig c = unit_gains();
  c.mode = "curvature";
  c.speed_mps = 8.0;
  c.max_lateral_accel_mps2 = 2.0;
  c.corner_decel_mps2 = 1.0;
  c.lead_s = 0.0;
  return c;
}

TEST(PathFollower, CurvatureAwareSlowsDownBeforeACurveSeveralVerticesAhead) {
  const double R = 4.0;
  const Route route = left_turn(30.0, R);
  PathFollower f(curvature_gains());
  // 10 m before the curve the window already holds it: slower than the cruise, and never
  // slower than the curve needs (smoothing only lowers the curvature it sees).
  const double v_curve = std::sqrt(2.0 * R);
  const double before = f.follow(route.window_after(20)).speed_mps;
  EXPECT_LT(before, 8.0);
  EXPECT_GE(before, std::sqrt(v_curve * v_curve + 2.0 * 1.0 * 8.0) - 1e-6);
  // On the curve: about the speed that keeps v^2 / R within the lateral limit.
  const double on = f.follow(route.window_after(32)).speed_mps;
  EXPECT_GE(on, v_curve - 1e-6);
  EXPECT_LT(on, 1.3 * v_curve);
  // Far from any curve: the cruise.
  Route long_straight;
  for (int i = 0; i < 40; ++i) {
    long_straight.points.emplace_back(i, 0.0, 0.0);
  }
  EXPECT_NEAR(f.follow(long_straight.window_after(0)).speed_mps, 8.0, 1e-9);
}

TEST(PathFollower, CurvatureAwareFeedsTheTurnForwardTowardsItsInside) {
  const double R = 8.0;
  const Route route = left_turn(30.0, R);
  PathFollower f(curvature_gains());
  FollowInput in = route.window_after(32);  // on the curve
  auto out = f.follow(in);
  in.v_leaf = out.v_ref;  // on the path at the reference velocity: only the feed-forward acts
  out = f.follow(in);
  const Eigen::Vector2d t = out.v_ref.head<2>().normalized();
  const Eigen::Vector2d left(-t.y(), t.x());
  const double centripetal = out.speed_mps * out.speed_mps / R;
  EXPECT_GT(out.accel.dot(left), 0.7 * centripetal) << "towards the inside (left)";
  EXPECT_LT(out.accel.dot(left), 1.05 * centripetal);
  // The velocity reference already turns with the path (the paper's points at the next vertex).
  EXPECT_GT(out.v_ref.y(), 0.0);
  // The paper's follower has none of this: on the path at its own reference, it commands nothing.
  PathFollower paper(unit_gains());
  FollowInput pin = route.window_after(32);
  pin.v_leaf = paper.follow(pin).v_ref;
  EXPECT_NEAR(paper.follow(pin).accel.norm(), 0.0, 1e-12);
}

// A point mass flying along the x axis with a constant lateral disturbance d (a steady wind's
// drag), at 50 Hz, its acceleration the follower's command; returns the final cross-track.
double steady_offset(PathFollower& f, double d, double seconds,
                     Eigen::Vector2d* integral = nullptr) {
  FollowInput in;
  in.window[0] = Eigen::Vector3d(1e4, 0, 0);
  in.window_count = 1;
  in.distance_to_start_m = 1e4;
  in.yaw_enu_rad = 0.3;  // any heading: the integral lives in ENU
  in.psi = 0.0;
  in.dt_s = 0.02;
  FollowOutput out;
  for (int k = 0; k < static_cast<int>(seconds / in.dt_s); ++k) {
    out = f.follow(in);
    const Eigen::Vector2d a = out.accel + Eigen::Vector2d(0.0, d);
    in.v_leaf.head<2>() += a * in.dt_s;
    in.p_leaf.head<2>() += in.v_leaf.head<2>() * in.dt_s;
  }
  if (integral != nullptr) {
    *integral = out.integral_accel;
  }
  return std::abs(in.p_leaf.y());
}

TEST(PathFollower, IntegralActionRemovesTheSteadyOffsetOfAWind) {
  PathFollowerConfig c = unit_gains();  // tau_theta 2 s: the PD alone leaves d tau^2
  PathFollower pd(c);
  EXPECT_NEAR(steady_offset(pd, 0.3, 120.0), 0.3 * 4.0, 0.02);
  c.integral_time_s = 6.0;
  PathFollower pid(c);
  Eigen::Vector2d integral;
  EXPECT_LT(steady_offset(pid, 0.3, 120.0, &integral), 0.02);
  EXPECT_NEAR(integral.y(), -0.3, 0.01) << "the integral carries the disturbance";
}

// A steady deceleration along the path (the drag at cruise, a headwind): the velocity term
// alone leaves a shortfall of drag / Kp, the speed integral flies the reference speed.
double speed_shortfall(PathFollower& f, double drag_mps2, double seconds) {
  FollowInput in;
  in.window[0] = Eigen::Vector3d(1e5, 0, 0);
  in.window_count = 1;
  in.distance_to_start_m = 1e5;
  in.dt_s = 0.02;
  FollowOutput out;
  for (int k = 0; k < static_cast<int>(seconds / in.dt_s); ++k) {
    out = f.follow(in);
    const Eigen::Vector2d a = out.accel - Eigen::Vector2d(drag_mps2, 0.0);
    in.v_leaf.head<2>() += a * in.dt_s;
    in.p_leaf.head<2>() += in.v_leaf.head<2>() * in.dt_s;
  }
  return out.speed_mps - in.v_leaf.x();
}

TEST(PathFollower, TheSpeedIntegralFliesTheReferenceSpeedAgainstDrag) {
  PathFollowerConfig c = unit_gains();  // Kp = 2 zeta / tau = 1 /s
  c.speed_integral_time_s = 0.0;
  PathFollower p(c);
  EXPECT_NEAR(speed_shortfall(p, 0.5, 60.0), 0.5, 0.02);
  c.speed_integral_time_s = 4.0;
  PathFollower pi(c);
  EXPECT_LT(std::abs(speed_shortfall(pi, 0.5, 60.0)), 0.02);
}

TEST(PathFollower, TheIntegralIsClampedAndForgottenOnReset) {
  PathFollowerConfig c = unit_gains();
  c.integral_time_s = 6.0;
  c.max_integral_accel_mps2 = 0.2;
  PathFollower f(c);
  Eigen::Vector2d integral;
  steady_offset(f, 0.5, 120.0, &integral);  // more than the integral may command
  EXPECT_NEAR(integral.norm(), 0.2, 1e-9);
  f.reset();
  FollowInput still = straight(10.0);
  EXPECT_EQ(f.follow(still).integral_accel, Eigen::Vector2d::Zero());
}

TEST(PathFollower, TheIntegralKeepsItsDirectionWhenTheTrunkTurns) {
  PathFollowerConfig c = unit_gains();
  c.integral_time_s = 6.0;
  PathFollower f(c);
  Eigen::Vector2d before;
  steady_offset(f, 0.3, 60.0, &before);
  // The next trunk's heading is 90 degrees to the left of the last one's: the same ENU vector
  // reads 90 degrees to the right in the new trunk frame (psi = -90 degrees, the same yaw):
  // (x, y) -> (y, -x).
  FollowInput in = straight(10.0);
  in.yaw_enu_rad = 0.3;
  in.psi = -M_PI / 2;
  const Eigen::Vector2d after = f.follow(in).integral_accel;
  EXPECT_NEAR(after.x(), before.y(), 1e-5);  // one more step integrated since `before`
  EXPECT_NEAR(after.y(), -before.x(), 1e-5);
}

// The return at the learn's speed (speed_source learn): what goes wrong otherwise is a return
// at the paper's 3 m/s on a battery the 7 m/s learn has spent, or one that meets a slower
// learned stretch (a climb-out, a hover) too fast to brake for.
FollowInput learned(double speed_mps, std::size_t vertices, double spacing_m) {
  FollowInput in;
  for (std::size_t k = 0; k < vertices; ++k) {
    in.window[k] = Eigen::Vector3d(spacing_m * static_cast<double>(k + 1), 0, 0);
    in.window_speed_mps[k] = speed_mps;
  }
  in.window_count = vertices;
  in.distance_to_start_m = 1000.0;
  return in;
}

TEST(PathFollower, TheLearnedSpeedIsFlownWithinItsBounds) {
  PathFollowerConfig c;
  c.speed_source = "learn";
  c.speed_mps = 3.0;
  c.max_speed_mps = 10.0;
  PathFollower f(c);
  const Eigen::Vector3d here = Eigen::Vector3d::Zero();
  EXPECT_DOUBLE_EQ(f.cruise_speed(learned(7.0, 8, 2.0), here), 7.0);
  EXPECT_DOUBLE_EQ(f.cruise_speed(learned(14.0, 8, 2.0), here), 10.0) << "max_speed_mps";
  EXPECT_DOUBLE_EQ(f.cruise_speed(learned(0.2, 8, 2.0), here), c.min_speed_mps);
  EXPECT_DOUBLE_EQ(f.cruise_speed(learned(0.0, 8, 2.0), here), 3.0) << "no times in the map";
  FollowInput lost = learned(7.0, 8, 2.0);
  lost.localization_failures = 2;
  EXPECT_DOUBLE_EQ(f.cruise_speed(lost, here), 3.0) << "dead reckoning: no faster than speed_mps";
  c.speed_source = "fixed";
  EXPECT_DOUBLE_EQ(PathFollower(c).cruise_speed(learned(7.0, 8, 2.0), here), 3.0);
}

TEST(PathFollower, ASlowerLearnedStretchAheadIsBrakedFor) {
  PathFollowerConfig c;
  c.speed_source = "learn";
  c.corner_decel_mps2 = 1.0;
  PathFollower f(c);
  FollowInput in = learned(7.0, 8, 2.0);
  in.window_speed_mps[5] = 2.0;  // its stretch starts at window[4], 10 m ahead
  EXPECT_NEAR(f.cruise_speed(in, Eigen::Vector3d::Zero()), std::sqrt(2.0 * 2.0 + 2.0 * 10.0), 1e-9);
  // On it, the stretch's own speed.
  FollowInput on = learned(7.0, 8, 2.0);
  on.window_speed_mps[0] = 2.0;
  EXPECT_NEAR(f.cruise_speed(on, Eigen::Vector3d::Zero()), 2.0, 1e-9);
  // The follower flies it and says why (a straight, far from home): the slower stretch ahead.
  EXPECT_NEAR(f.follow(in).speed_mps, std::sqrt(24.0), 1e-6);
  EXPECT_EQ(f.follow(in).speed_limit, SpeedLimit::kLearnedAhead);
  EXPECT_EQ(f.follow(on).speed_limit, SpeedLimit::kCruise);
  in.distance_to_start_m = 3.0;  // 3 m from home: the arrival's sqrt(2 a d) is the lower
  EXPECT_EQ(f.follow(in).speed_limit, SpeedLimit::kArrival);
  in.distance_to_start_m = 1000.0;
  in.localization_failures = 1;
  EXPECT_EQ(f.follow(in).speed_limit, SpeedLimit::kLocalization);
}

}  // namespace
}  // namespace homeward::control
