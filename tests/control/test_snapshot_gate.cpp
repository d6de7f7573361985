// The snapshot jump gate, case by case: what a user would see go wrong is the vehicle flying to
// a localization on the wrong stretch of the route (a jump let through), or HOLD after a camera
// blackout that never recovers because VO's correction is taken for a jump.

#include <gtest/gtest.h>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/hold_target.hpp"
#include "homeward/control_rt/position_uncertainty.hpp"
#include "homeward/control_rt/snapshot_gate.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::control {
namespace {

constexpr double kMaxJump = 2.0;

// A return snapshot with the leaf at p in its trunk's sensor frame, moving at v.
ipc::LocalizationSnapshot at(uint64_t trunk, const Eigen::Vector3d& p, double t_s,
                             const Eigen::Vector3d& v = Eigen::Vector3d::Zero()) {
  ipc::LocalizationSnapshot s;
  s.phase = ipc::Phase::kReturn;
  s.placed = 1;
  s.localized = true;
  s.vo_ok = true;
  s.trunk_vertex_id = trunk;
  s.image_t_ns = seconds_to_ns(t_s);
  s.T_leaf_trunk = ipc::to_msg(Transform(Eigen::Matrix3d::Identity(), -p));
  for (int i = 0; i < 3; ++i) {
    s.leaf_velocity_in_trunk_mps[i] = v[i];
  }
  // The route ahead: vertices trunk-1, trunk-2 every 5 m along +z (the camera's forward).
  s.window_count = 2;
  for (uint32_t i = 0; i < 2; ++i) {
    s.window[i].id = trunk - 1 - i;
    s.window[i].T_trunk_vertex =
        ipc::to_msg(Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 5.0 * (i + 1))));
  }
  return s;
}

// The gate after accepting `first`.
struct Gate {
  SnapshotGate gate{kMaxJump};
  ipc::LocalizationSnapshot last;
  explicit Gate(const ipc::LocalizationSnapshot& first) {
    gate.judge(first, nullptr);
    gate.accepted(first);
    last = first;
  }
  GateVerdict judge(const ipc::LocalizationSnapshot& s) { return gate.judge(s, &last); }
};

TEST(SnapshotGate, WhereTheVelocitySaysIsTakenAndSidewaysIsAJump) {
  const Eigen::Vector3d v(0, 0, 3.0);
  Gate g(at(10, Eigen::Vector3d(0, 0, 1.0), 1.0, v));
  const auto on = g.judge(at(10, Eigen::Vector3d(0.1, 0, 1.15), 1.05, v));
  EXPECT_TRUE(on.gated);
  EXPECT_FALSE(on.jump);
  EXPECT_TRUE(g.judge(at(10, Eigen::Vector3d(2.5, 0, 1.15), 1.05, v)).jump);
}

TEST(SnapshotGate, NothingIsGatedBeforeTheFirstPlacementOrInTheLearn) {
  ipc::LocalizationSnapshot searching = at(0, Eigen::Vector3d::Zero(), 1.0);
  searching.placed = 0;
  searching.localized = false;
  Gate g(searching);
  EXPECT_FALSE(g.gate.anchored());
  const auto first_placement = g.judge(at(130, Eigen::Vector3d(40, 0, 3), 1.05));
  EXPECT_FALSE(first_placement.gated) << "the first placement is anywhere on the route";
  ipc::LocalizationSnapshot learn = at(5, Eigen::Vector3d::Zero(), 1.0);
  learn.phase = ipc::Phase::kLearn;
  Gate l(learn);
  EXPECT_FALSE(l.judge(at(9, Eigen::Vector3d(30, 0, 0), 1.05)).gated);
}

TEST(SnapshotGate, AcrossATrunkChangeTheLeafIsComparedInTheOldTrunk) {
  Gate g(at(10, Eigen::Vector3d(0, 0, 4.8), 1.0, Eigen::Vector3d(0, 0, 3.0)));
  // Trunk 9 is 5 m ahead: the leaf at 4.8 + 0.15 in trunk 10 is -0.05 in trunk 9.
  const auto next = g.judge(at(9, Eigen::Vector3d(0, 0, -0.05), 1.05));
  EXPECT_TRUE(next.gated);
  EXPECT_FALSE(next.jump);
  EXPECT_NEAR((next.T_new_old * Eigen::Vector3d(0, 0, 5.0)).norm(), 0.0, 1e-12);
  // A trunk that neither window links: further along the route than a frame allows.
  EXPECT_TRUE(g.judge(at(40, Eigen::Vector3d::Zero(), 1.05)).jump);
}

TEST(SnapshotGate, BlindTimeWidensTheGateButRejectedSnapshotsDoNot) {
  // VO dead-reckoned for 2 s: its correction of up to 2 + 1.5 x 2 m is taken.
  ipc::LocalizationSnapshot seeing = at(10, Eigen::Vector3d::Zero(), 1.0);
  Gate g(seeing);
  ipc::LocalizationSnapshot blind = at(10, Eigen::Vector3d::Zero(), 3.0);
  blind.vo_ok = false;
  ASSERT_FALSE(g.judge(blind).jump);
  g.gate.accepted(blind);
  g.last = blind;
  EXPECT_FALSE(g.judge(at(10, Eigen::Vector3d(4.5, 0, 0), 3.05)).jump);
  EXPECT_TRUE(g.judge(at(10, Eigen::Vector3d(5.5, 0, 0), 3.05)).jump);
  // A gap in the snapshots is blind time too; a bogus jump that keeps arriving is not.
  Gate gap(at(10, Eigen::Vector3d::Zero(), 1.0));
  EXPECT_FALSE(gap.judge(at(10, Eigen::Vector3d(4.0, 0, 0), 3.0)).jump);
  Gate bogus(at(10, Eigen::Vector3d::Zero(), 1.0));
  for (int k = 1; k <= 40; ++k) {
    EXPECT_TRUE(bogus.judge(at(10, Eigen::Vector3d(4.0, 0, 0), 1.0 + 0.05 * k)).jump) << k;
  }
}

// HOLD's point follows the chain from trunk to trunk, and is only given in the trunk it is held
// in: a HOLD that began on trunk 10 must brake back to the same ground point on trunk 9.
TEST(HoldTarget, ThePointFollowsTheTrunkItIsHeldIn) {
  HoldTarget h;
  EXPECT_FALSE(h.in_trunk_vehicle(10, Transform()));
  h.set(10, Eigen::Vector3d(0, 0, 4.0));
  const Transform T_9_10(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -5.0));
  h.on_trunk_change(11, 12, T_9_10);  // not the trunk it is held in: nothing
  EXPECT_TRUE(h.in_trunk_vehicle(10, Transform()));
  h.on_trunk_change(10, 9, T_9_10);
  EXPECT_FALSE(h.in_trunk_vehicle(10, Transform()));
  const auto p = h.in_trunk_vehicle(9, Transform());
  ASSERT_TRUE(p);
  EXPECT_NEAR((*p - Eigen::Vector3d(0, 0, -1.0)).norm(), 0.0, 1e-12);
  h.clear();
  EXPECT_FALSE(h.in_trunk_vehicle(9, Transform()));
}

// The position sigma control judges: the vehicle's, with the camera's lever arm, along the worst
// direction. A camera 1 m from the vehicle origin with 0.1 rad of attitude uncertainty puts the
// vehicle 0.1 m off, which the translation block alone does not say.
TEST(PositionSigma, TheWorstDirectionWithTheLeverArm) {
  ipc::LocalizationSnapshot s;
  s.T_leaf_trunk = ipc::to_msg(Transform());
  s.T_sensor_vehicle_leaf = ipc::to_msg(Transform());
  // Translation only, correlated: x and y each 0.3^2 with correlation 0.9: the worst direction
  // (x + y) has variance 0.09 (1 + 0.9).
  s.covariance[0] = s.covariance[7] = 0.09;
  s.covariance[1] = s.covariance[6] = 0.081;
  EXPECT_NEAR(position_sigma_m(s), std::sqrt(0.09 * 1.9), 1e-9);
  // Rotation only, about the camera's x axis, the vehicle 1 m along its z: 0.1 m along y.
  ipc::LocalizationSnapshot r;
  r.T_leaf_trunk = ipc::to_msg(Transform());
  r.T_sensor_vehicle_leaf =
      ipc::to_msg(Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1.0)));
  r.covariance[21] = 0.01;  // phi_x
  EXPECT_NEAR(position_sigma_m(r), 0.1, 1e-9);
}

}  // namespace
}  // namespace homeward::control
