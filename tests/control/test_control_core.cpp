// One mission through ControlCore with a fake clock: learn, GPS lost, the return along a
// straight route with a lateral offset, a snapshot outage (HOLD, then recovery), arrival and
// HOME_HOVER; and the gimbal controller's geometry.

#include <gtest/gtest.h>

#include <cstring>

#include <cmath>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/gimbal_controller.hpp"

namespace homeward::control {
namespace {

// The camera looks straight back along the route, level: sensor z = vehicle -x.
Transform sensor_looking_back() {
  GimbalJoints j;
  j.yaw = M_PI;
  return T_sensor_vehicle(CameraMount{}, j, 0.0, 0.0);
}

// A snapshot for a leaf at p_leaf (trunk vehicle frame) on a route of vertices every 5 m along
// -x towards the start at x = -start_distance... in trunk coordinates the next vertex is at -5.
ipc::LocalizationSnapshot snapshot_at(const Eigen::Vector3d& p_leaf_v, double distance_to_start,
                                      int64_t t_ns, uint64_t trunk_id) {
  ipc::LocalizationSnapshot s;
  const Transform T_sv = sensor_looking_back();
  const Transform T_vtrunk_vleaf(Eigen::Matrix3d::Identity(), p_leaf_v);
  // T_leaf_trunk (sensor frames) = T_sv * T_vleaf_vtrunk * T_vs
  const Transform T_leaf_trunk = T_sv * T_vtrunk_vleaf.inverse() * T_sv.inverse();
  s.T_leaf_trunk = ipc::to_msg(T_leaf_trunk);
  s.T_sensor_vehicle_leaf = ipc::to_msg(T_sv);
  s.T_sensor_vehicle_trunk = ipc::to_msg(T_sv);
  s.image_t_ns = t_ns;
  s.publish_t_ns = t_ns;
  s.phase = ipc::Phase::kReturn;
  s.placed = 1;
  s.localized = true;
  s.vo_ok = true;
  s.localization_inliers = 80;
  s.covariance[0] = s.covariance[7] = s.covariance[14] = 0.01;
  s.trunk_vertex_id = trunk_id;
  const int n = static_cast<int>(std::min(3.0, std::floor(distance_to_start / 5.0)));
  for (int i = 0; i < n; ++i) {
    // Vertex i+1 is 5 (i+1) m behind the trunk along vehicle -x.
    const Transform T_vtrunk_vvertex(Eigen::Matrix3d::Identity(),
                                     Eigen::Vector3d(-5.0 * (i + 1), 0.0, 0.0));
    s.window[i].id = trunk_id - static_cast<uint64_t>(i) - 1;
    s.window[i].T_trunk_vertex = ipc::to_msg(T_sv * T_vtrunk_vvertex * T_sv.inverse());
  }
  s.window_count = static_cast<uint32_t>(n);
  s.distance_to_start_m = distance_to_start;
  s.map_vertex_count = 40;
  return s;
}

struct Harness {
  ControlConfig config;
  ControlCore core;
  drivers::AutopilotTelemetry autopilot;
  drivers::GimbalState gimbal;
  ipc::LocalizationSnapshot snapshot;
  std::vector<Transition> transitions;
  ControlOutputs out;
  int64_t now = kNsPerSecond;
  bool rt_granted = true;
  bool attitude_stopped = false;  // ATTITUDE stops; HEARTBEAT goes on

  explicit Harness(const ControlConfig& c) : config(c), core(c) {
    autopilot.link_ok = true;
    autopilot.gps_ok = true;
    autopilot.armed = true;
    autopilot.position_enu_m[2] = 12.0;  // in the air
    // The firmware's parameters read (none held: the configured values stand in).
    autopilot.parameters.complete = true;
    autopilot.parameters.generation = 1;
    gimbal.online = true;
    gimbal.status_received = true;
    gimbal.status_fresh = true;
  }
  /// A return commanded from IDLE, with perception's map there (control restarted in the air).
  void command_return() {
    // What perception publishes with a map and not yet placed on it: no trunk, no window.
    ipc::LocalizationSnapshot mapped;
    mapped.phase = ipc::Phase::kLearn;
    mapped.map_vertex_count = 40;
    mapped.image_t_ns = now + 20 * kNsPerMs;
    step(&mapped, {ipc::OperatorCommand{}});
    ipc::OperatorCommand c;
    c.type = ipc::CommandType::kReturn;
    step(nullptr, {c});
  }
  void step(const ipc::LocalizationSnapshot* s, std::vector<ipc::OperatorCommand> cmds = {},
            const drivers::ModeResult* result = nullptr) {
    now += 20 * kNsPerMs;
    autopilot.last_heartbeat_ns = now;
    autopilot.position_t_ns = now;
    if (!attitude_stopped) {
      autopilot.attitude_t_ns = now;
    }
    gimbal.last_node_status_ns = now;
    gimbal.last_status_ns = now;
    ControlInputs in;
    in.now_ns = now;
    if (s != nullptr) {
      snapshot = *s;
      in.snapshot_new = true;
    }
    in.snapshot = &snapshot;
    in.autopilot = &autopilot;
    in.gimbal = &gimbal;
    in.commands = cmds.data();
    in.command_count = cmds.size();
    in.operator_heard_ns = now;
    in.mode_result = result;
    in.rt_granted = rt_granted;
    core.step(in, out);
    for (std::size_t i = 0; i < out.transition_count; ++i) {
      transitions.push_back(out.transitions[i]);
    }
  }
};

ipc::OperatorCommand command(ipc::CommandType t) {
  ipc::OperatorCommand c;
  c.type = t;
  return c;
}

// The operator's return while the autopilot's link is down mid-learn is not granted; the map
// must go on growing, or the GPS loss later returns along a route cut short. Perception maps
// until homeward has the controls, then localizes.
TEST(ControlCore, ADeniedReturnLeavesPerceptionMappingUntilTheReturnIsFlown) {
  Harness h{ControlConfig{}};
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(h.out.status.perception_mode, ipc::PerceptionMode::kMap);
  h.autopilot.link_ok = false;
  h.step(nullptr, {command(ipc::CommandType::kReturn)});
  EXPECT_EQ(h.core.state(), State::kLearn);
  EXPECT_EQ(h.out.status.perception_mode, ipc::PerceptionMode::kMap) << "a denied return";
  h.autopilot.link_ok = true;
  h.autopilot.gps_ok = false;
  for (int i = 0; i < 30 && h.core.state() == State::kLearn; ++i) {
    h.step(nullptr);
  }
  ASSERT_EQ(h.core.state(), State::kReturn);
  EXPECT_EQ(h.out.status.perception_mode, ipc::PerceptionMode::kMap)
      << "the autopilot still flies the mission: the map goes on to where the vehicle is";
  h.autopilot.mode = FlightMode::kOffboard;
  h.step(nullptr);
  EXPECT_EQ(h.out.status.perception_mode, ipc::PerceptionMode::kLocalize);
}

// The hand-over from learn to return, before perception has placed itself on the route: its
// snapshots have no trunk yet, and following them would yaw the vehicle at the limit (the
// camera pitched down makes the identity pose a heading error of -pi/2), turning away the view
// being placed. Nor does the gimbal swing to the horizon, where the map never looked.
TEST(ControlCore, NoPathAndNoGimbalSwingBeforeTheFirstPlacement) {
  Harness h{ControlConfig{}};
  h.gimbal.pitch_rad = 1.05;  // looking at the ground, as during the learn
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  h.autopilot.gps_ok = false;
  for (int i = 0; i < 30 && h.core.state() == State::kLearn; ++i) {
    h.step(nullptr);
  }
  ASSERT_EQ(h.core.state(), State::kReturn);
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  h.autopilot.mode = FlightMode::kOffboard;
  ipc::LocalizationSnapshot searching;  // the return's, not yet placed: identities
  searching.phase = ipc::Phase::kReturn;
  searching.vo_ok = true;
  searching.map_vertex_count = 40;
  GimbalJoints down;
  down.pitch = 1.05;
  searching.T_sensor_vehicle_leaf = ipc::to_msg(T_sensor_vehicle(CameraMount{}, down, 0.0, 0.0));
  for (int i = 0; i < 10; ++i) {
    searching.image_t_ns = h.now;
    h.step(&searching, {}, i == 0 ? &ok : nullptr);
    ASSERT_EQ(h.core.state(), State::kReturn);
    ASSERT_TRUE(h.out.send_setpoint);
    EXPECT_DOUBLE_EQ(h.out.setpoint.yaw_rate_rad_s, 0.0);
    EXPECT_DOUBLE_EQ(h.out.setpoint.roll_rad, 0.0);
    EXPECT_DOUBLE_EQ(h.out.setpoint.pitch_rad, 0.0);
    EXPECT_FALSE(h.out.send_gimbal) << "no path: the gimbal keeps its own stabilisation";
  }
  h.step(nullptr, {command(ipc::CommandType::kHold)});
  ASSERT_EQ(h.core.state(), State::kHold);
  ASSERT_TRUE(h.out.send_gimbal);
  EXPECT_NEAR(h.out.gimbal.pitch_rad, 1.05, 1e-9) << "HOLD keeps the camera where it is";
  // The first placed snapshot: a path, and the gimbal moves from where it was, rate-limited.
  h.step(nullptr, {command(ipc::CommandType::kResume)});
  auto placed = snapshot_at(Eigen::Vector3d(0.0, -1.0, 0.0), 20.0, h.now, 100);
  h.step(&placed);
  ASSERT_TRUE(h.out.send_gimbal);
  EXPECT_NEAR(h.out.gimbal.pitch_rad, 1.05 - 1.5 * 0.02, 1e-6) << "max_rate_rad_s from 1.05";
}

// PX4 turns to the first waypoint over the take-off point before it flies off, so the route's
// first keyframes are one place seen at several headings: the trunk there, with those vertices
// still in the window, is home.
TEST(ControlCore, ARouteThatStartsWithATurnInPlaceArrivesHome) {
  Harness h{ControlConfig{}};
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  h.autopilot.gps_ok = false;
  for (int i = 0; i < 30 && h.core.state() == State::kLearn; ++i) {
    h.step(nullptr);
  }
  ASSERT_EQ(h.core.state(), State::kReturn);
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  auto s = snapshot_at(Eigen::Vector3d(0.3, -0.2, 0.0), 0.0, h.now, 23);
  const Transform T_sv = sensor_looking_back();
  for (uint32_t i = 0; i < 5; ++i) {
    const Transform T_vtrunk_vvertex(rotation_from_euler(0.0, 0.0, -0.2 * (i + 1)),
                                     Eigen::Vector3d::Zero());
    s.window[i].id = 22 - i;
    s.window[i].T_trunk_vertex = ipc::to_msg(T_sv * T_vtrunk_vvertex * T_sv.inverse());
  }
  s.window_count = 5;
  h.step(&s, {}, &ok);
  EXPECT_EQ(h.core.state(), State::kHomeHover);
}

TEST(ControlCore, LearnGpsLossReturnHoldRecoverAndHomeHover) {
  Harness h{ControlConfig{}};
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(h.core.state(), State::kLearn);
  EXPECT_FALSE(h.out.send_setpoint) << "in the learn phase the autopilot flies the mission";

  // GPS goes bad: confirmed after 0.5 s, the return starts by itself and asks for offboard.
  h.autopilot.gps_ok = false;
  for (int i = 0; i < 30 && h.core.state() == State::kLearn; ++i) {
    h.step(nullptr);
  }
  ASSERT_EQ(h.core.state(), State::kReturn);
  EXPECT_EQ(h.transitions.back().cause, Cause::kGpsLost);
  EXPECT_TRUE(h.out.request_mode);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kOffboard);
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};

  // Flying back: 2 m to the right of the route, 20 m from home.
  auto s = snapshot_at(Eigen::Vector3d(0.0, -2.0, 0.0), 20.0, h.now, 100);
  h.step(&s, {}, &ok);
  ASSERT_TRUE(h.out.send_setpoint);
  EXPECT_NEAR(h.out.follow.cross_track_m, 2.0, 1e-6);
  EXPECT_LT(h.out.setpoint.roll_rad, 0.0) << "bank left (FLU roll < 0) towards the route";
  EXPECT_LT(h.out.setpoint.pitch_rad, 0.0) << "the route runs along -x: tilt nose up to go back";
  EXPECT_TRUE(h.out.send_gimbal);

  // Perception stalls: HOLD after 0.5 s, hovering level.
  for (int i = 0; i < 30 && h.core.state() == State::kReturn; ++i) {
    h.step(nullptr);
  }
  ASSERT_EQ(h.core.state(), State::kHold);
  EXPECT_EQ(h.transitions.back().cause, Cause::kSnapshotStale);
  EXPECT_DOUBLE_EQ(h.out.setpoint.roll_rad, 0.0);
  EXPECT_DOUBLE_EQ(h.out.setpoint.pitch_rad, 0.0);

  // It comes back: the return resumes.
  s = snapshot_at(Eigen::Vector3d(0.0, -1.0, 0.0), 19.0, h.now, 100);
  h.step(&s);
  EXPECT_EQ(h.core.state(), State::kReturn);
  EXPECT_EQ(h.transitions.back().cause, Cause::kLocalizationRecovered);

  // Arriving: the trunk is the start of the route and the leaf is on it.
  s = snapshot_at(Eigen::Vector3d(0.3, -0.2, 0.0), 0.0, h.now, 100);
  h.step(&s);
  EXPECT_EQ(h.core.state(), State::kHomeHover);
  EXPECT_EQ(h.transitions.back().cause, Cause::kArrivedHome);
  EXPECT_TRUE(h.out.send_setpoint);

  // The pilot takes over.
  h.step(nullptr, {command(ipc::CommandType::kReleaseToPilot)});
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kAltitude);
  EXPECT_FALSE(h.out.send_setpoint);
}

TEST(ControlCore, NanSnapshotIsNeverUsedAndEndsInHold) {
  Harness h{ControlConfig{}};
  h.command_return();
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  auto good = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
  h.step(&good, {}, &ok);
  auto bad = good;
  bad.T_leaf_trunk.x = std::nan("");
  for (int i = 0; i < 30 && h.core.state() == State::kReturn; ++i) {
    bad.image_t_ns = h.now;
    h.step(&bad);
    EXPECT_TRUE(std::isfinite(h.out.setpoint.roll_rad));
  }
  EXPECT_EQ(h.core.state(), State::kHold);
  EXPECT_EQ(h.transitions.back().cause, Cause::kSnapshotInvalid);
}

TEST(ControlCore, AJumpOfTheLeafIsRejected) {
  Harness h{ControlConfig{}};
  h.command_return();
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
  h.step(&s, {}, &ok);
  for (int i = 0; i < 30 && h.core.state() == State::kReturn; ++i) {
    s = snapshot_at(Eigen::Vector3d(0.0, 5.0, 0.0), 50.0, h.now, 10);  // 5 m sideways at once
    h.step(&s);
  }
  EXPECT_EQ(h.core.state(), State::kHold);
  EXPECT_EQ(h.transitions.back().cause, Cause::kSnapshotJump);
}

TEST(ControlCore, UnacknowledgedOffboardSwitchReleasesToThePilot) {
  Harness h{ControlConfig{}};
  h.command_return();
  const int64_t asked = h.now;
  for (int i = 0; i < 400 && h.core.state() != State::kManual; ++i) {
    auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
    h.step(&s);
  }
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kModeRejected);
  EXPECT_NEAR(ns_to_seconds(h.now - asked), h.config.safety.ack_timeout_s, 0.03);
}

// The return, flying by vision in the offboard mode the autopilot confirmed.
void start_return(Harness& h) {
  h.autopilot.gps_ok = false;
  h.autopilot.mode = drivers::FlightMode::kAltitude;
  h.command_return();
  ASSERT_TRUE(h.out.request_mode);
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  h.autopilot.mode = drivers::FlightMode::kOffboard;
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
  h.step(&s, {}, &ok);
  ASSERT_TRUE(h.core.authority().held());
}

TEST(ControlCore, APilotTakeoverIsHonouredWithinOnePeriodAndNeverUndone) {
  Harness h{ControlConfig{}};
  start_return(h);
  const uint32_t requests = h.core.mode_requests();
  h.autopilot.mode = drivers::FlightMode::kAltitude;  // the RC switch to ALT_HOLD
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
  h.step(&s);
  ASSERT_EQ(h.core.state(), State::kManual) << "in the first cycle that sees the new mode";
  EXPECT_EQ(h.transitions.back().cause, Cause::kPilotTakeover);
  EXPECT_FALSE(h.out.send_setpoint) << "the stream stops";
  EXPECT_FALSE(h.out.request_mode);
  // Good snapshots, a localization that would lift a HOLD: homeward asks for nothing.
  for (int i = 0; i < 200; ++i) {
    s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
    h.step(&s, i == 50 ? std::vector<ipc::OperatorCommand>{command(ipc::CommandType::kResume)}
                       : std::vector<ipc::OperatorCommand>{});
    EXPECT_FALSE(h.out.request_mode) << "cycle " << i;
    EXPECT_FALSE(h.out.send_setpoint);
  }
  EXPECT_EQ(h.core.mode_requests(), requests);
  // The operator hands authority back: HOLD, hovering, asking for the offboard mode again.
  h.step(&s, {command(ipc::CommandType::kTakeAuthority)});
  EXPECT_EQ(h.core.state(), State::kHold);
  EXPECT_TRUE(h.out.send_setpoint);
  ASSERT_TRUE(h.out.request_mode);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kOffboard);
}

TEST(ControlCore, ATakeoverWithdrawsTheModeSwitchStillInFlight) {
  Harness h{ControlConfig{}};
  h.autopilot.mode = drivers::FlightMode::kAltitude;
  h.command_return();  // asks for OFFBOARD, not yet acked
  ASSERT_TRUE(h.out.request_mode);
  h.autopilot.mode = drivers::FlightMode::kLoiter;  // the pilot flips to LOITER meanwhile
  h.step(nullptr);
  EXPECT_EQ(h.core.state(), State::kManual);
  ASSERT_TRUE(h.out.request_mode);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kUnknown) << "the retries are withdrawn";
}

TEST(ControlCore, TheAutopilotsOwnLandIsAnAutopilotFailsafe) {
  Harness h{ControlConfig{}};
  start_return(h);
  h.autopilot.mode = drivers::FlightMode::kLand;
  h.step(nullptr);
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kAutopilotFailsafe);
  EXPECT_FALSE(h.out.request_mode) << "no ALT_HOLD request over the autopilot's LAND";
}

TEST(ControlCore, TheEkfFailsafeOnGpsLossStartsTheReturnInsteadOfATakeover) {
  Harness h{ControlConfig{}};
  h.autopilot.mode = drivers::FlightMode::kLoiter;
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  ASSERT_TRUE(h.out.request_mode);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kMission);
  h.autopilot.mode = drivers::FlightMode::kMission;
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  ASSERT_EQ(h.core.state(), State::kLearn);
  h.autopilot.gps_ok = false;
  h.step(nullptr);
  h.autopilot.mode = drivers::FlightMode::kLand;  // FS_EKF_ACTION = 1
  h.autopilot.failsafe_active = true;             // its HEARTBEAT: MAV_STATE_CRITICAL
  bool offboard_requested = false;
  for (int i = 0; i < 40; ++i) {
    h.step(nullptr);
    offboard_requested = offboard_requested ||
                         (h.out.request_mode && h.out.mode.mode == drivers::FlightMode::kOffboard);
  }
  EXPECT_EQ(h.core.state(), State::kReturn);
  EXPECT_EQ(h.transitions.back().cause, Cause::kGpsLost);
  EXPECT_TRUE(offboard_requested);
}

// The same LAND without the firmware's word for it (MAV_STATE_ACTIVE) is not the failsafe: the
// pilot or the ground switched, and homeward asks for nothing more.
TEST(ControlCore, AnUncorroboratedLandAfterGpsLossIsATakeover) {
  Harness h{ControlConfig{}};
  h.autopilot.mode = drivers::FlightMode::kLoiter;
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  h.autopilot.mode = drivers::FlightMode::kMission;
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  h.autopilot.gps_ok = false;
  h.step(nullptr);
  h.autopilot.mode = drivers::FlightMode::kLand;
  h.step(nullptr);
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kAutopilotFailsafe);
  const uint32_t requests = h.core.mode_requests();
  for (int i = 0; i < 40; ++i) {
    h.step(nullptr);
  }
  EXPECT_EQ(h.core.mode_requests(), requests) << "no GUIDED_NOGPS over the LAND";
}

// The pilot flips to ALT_HOLD 0.2 s after GPS fails in the learn: before the return's own
// switch. That is the pilot's, whatever FS_EKF_ACTION says.
TEST(ControlCore, APilotsAltHoldAfterGpsLossInTheLearnIsATakeover) {
  ControlConfig c;
  c.authority.fs_ekf_action = 2;  // the EKF failsafe's own mode is ALT_HOLD too
  Harness h{c};
  h.autopilot.mode = drivers::FlightMode::kLoiter;
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  h.autopilot.mode = drivers::FlightMode::kMission;
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  h.autopilot.gps_ok = false;
  for (int i = 0; i < 10; ++i) {
    h.step(nullptr);
  }
  h.autopilot.mode = drivers::FlightMode::kAltitude;  // MAV_STATE_ACTIVE: no failsafe
  h.step(nullptr);
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kPilotTakeover);
  const uint32_t requests = h.core.mode_requests();
  for (int i = 0; i < 100; ++i) {
    h.step(nullptr);
  }
  EXPECT_EQ(h.core.state(), State::kManual) << "GPS lost, but the pilot has it";
  EXPECT_EQ(h.core.mode_requests(), requests);
}

// The operator's return and the pilot's switch arrive in the same cycle: the pilot's switch is
// judged first, and the return (sent before the operator could see it) does not undo it.
TEST(ControlCore, AnOperatorCommandInTheCycleOfATakeoverDoesNotUndoIt) {
  Harness h{ControlConfig{}};
  h.command_return();
  ASSERT_EQ(h.core.state(), State::kReturn);
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  h.autopilot.mode = drivers::FlightMode::kOffboard;
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 30.0, h.now, 100);
  h.step(&s, {}, &ok);
  const uint32_t requests = h.core.mode_requests();
  h.autopilot.mode = drivers::FlightMode::kStabilize;
  h.step(nullptr, {command(ipc::CommandType::kTakeAuthority)});
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kPilotTakeover);
  EXPECT_EQ(h.core.mode_requests(), requests);
  EXPECT_EQ(h.out.status.verdicts[(h.out.status.verdict_count - 1) % ipc::ControlStatus::kVerdicts]
                .result,
            static_cast<uint8_t>(ipc::CommandVerdict::kDenied));
}

TEST(ControlCore, AReturnNeedsAMapAndAVehicleInTheAir) {
  Harness h{ControlConfig{}};
  h.step(nullptr, {command(ipc::CommandType::kReturn)});
  EXPECT_EQ(h.core.state(), State::kIdle) << "no snapshot, no map";
  EXPECT_FALSE(h.out.request_mode);
  ipc::LocalizationSnapshot empty;
  empty.phase = ipc::Phase::kIdle;
  empty.image_t_ns = h.now;
  h.step(&empty, {command(ipc::CommandType::kReturn)});
  EXPECT_EQ(h.core.state(), State::kIdle) << "perception's map has no vertex";
  Harness pad{ControlConfig{}};
  pad.autopilot.position_enu_m[2] = 0.1;  // on the pad, armed
  pad.command_return();
  EXPECT_EQ(pad.core.state(), State::kIdle);
  EXPECT_FALSE(pad.out.request_mode);
  Harness air{ControlConfig{}};
  air.command_return();
  EXPECT_EQ(air.core.state(), State::kReturn) << "control restarted in the air, with a map";
}

TEST(ControlCore, ReturnOnLearnPhaseSnapshotsEndsInManualAfterItsBound) {
  Harness h{ControlConfig{}};
  h.command_return();
  ASSERT_EQ(h.core.state(), State::kReturn);
  const int64_t start = h.now - 20 * kNsPerMs;  // entered in command_return's last cycle
  drivers::ModeResult ok{h.out.mode.id, drivers::FlightMode::kOffboard, true, 0};
  ipc::LocalizationSnapshot learn;
  learn.phase = ipc::Phase::kLearn;
  learn.map_vertex_count = 40;
  learn.image_t_ns = h.now + 20 * kNsPerMs;
  h.step(&learn, {}, &ok);  // the autopilot switched; perception never began to localize
  for (int i = 0; i < 400 && h.core.state() != State::kManual; ++i) {
    learn.image_t_ns = h.now + 20 * kNsPerMs;
    h.step(&learn);
  }
  ASSERT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kPerceptionNotLocalizing);
  const double bound = h.config.safety.learn_snapshot_limit_s();
  EXPECT_NEAR(ns_to_seconds(h.now - start), bound, 0.05);
}

TEST(ControlCore, StaleAttitudeReleasesToThePilotWhileHeartbeatsGoOn) {
  Harness h{ControlConfig{}};
  h.command_return();
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 30.0, h.now, 100);
  h.step(&s);
  ASSERT_EQ(h.core.state(), State::kReturn);
  h.attitude_stopped = true;
  const int64_t stopped = h.now;
  for (int i = 0; i < 30 && h.core.state() == State::kReturn; ++i) {
    s.image_t_ns = h.now + 20 * kNsPerMs;
    h.step(&s);
  }
  EXPECT_LE(ns_to_seconds(h.now - stopped), h.config.safety.attitude_timeout_s + 0.021);
  EXPECT_EQ(h.core.state(), State::kManual);
  EXPECT_EQ(h.transitions.back().cause, Cause::kAttitudeLost);
}

TEST(ControlCore, ANonFiniteSetpointIsNeverSentAndResetsTheFollower) {
  Harness h{ControlConfig{}};
  h.command_return();
  auto s = snapshot_at(Eigen::Vector3d(0.0, -2.0, 0.0), 30.0, h.now, 100);
  h.step(&s);
  ASSERT_EQ(h.core.state(), State::kReturn);
  h.autopilot.yaw_rad = std::nan("");  // a NaN that got past the driver
  s.image_t_ns = h.now + 20 * kNsPerMs;
  h.step(&s);
  ASSERT_TRUE(h.out.send_setpoint);
  EXPECT_TRUE(std::isfinite(h.out.setpoint.roll_rad) && std::isfinite(h.out.setpoint.pitch_rad) &&
              std::isfinite(h.out.setpoint.climb_rate_mps));
  EXPECT_EQ(h.core.nonfinite_commands(), 1u);
  h.autopilot.yaw_rad = 0.0;
  for (int i = 0; i < 10; ++i) {
    s.image_t_ns = h.now + 20 * kNsPerMs;
    h.step(&s);
    EXPECT_TRUE(std::isfinite(h.out.setpoint.roll_rad)) << "the integral kept no NaN";
  }
  EXPECT_EQ(h.core.nonfinite_commands(), 1u);
}

TEST(ControlCore, TheLearnsHoldSaysItRequestsTheAutopilotsLoiter) {
  Harness h{ControlConfig{}};
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  h.step(nullptr, {command(ipc::CommandType::kHold)});
  ASSERT_EQ(h.core.state(), State::kHold);
  EXPECT_EQ(h.transitions.back().requested, drivers::FlightMode::kLoiter);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kLoiter);
}

TEST(ControlCore, StartMissionIsRefusedOutsideIdleAndManual) {
  Harness h{ControlConfig{}};
  start_return(h);
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_FALSE(h.out.request_mode) << "a GPS mission in the middle of a vision return";
  EXPECT_EQ(h.core.state(), State::kReturn);
}

// homeward-control on a serial port where no autopilot answers: learn and return are not
// "accepted" (the first word of the autopilot used to be "RETURN -> MANUAL: autopilot link
// lost"); the operator is told to try again, and learn is granted once the link is up.
TEST(ControlCore, LearnAndReturnWaitForAnAutopilotThatWasNeverHeard) {
  Harness h{ControlConfig{}};
  h.autopilot.link_ok = false;
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(h.core.state(), State::kIdle);
  ASSERT_GE(h.out.status.verdict_count, 1u);
  EXPECT_EQ(h.out.status.verdicts[0].result,
            static_cast<uint8_t>(ipc::CommandVerdict::kTemporarilyRejected));
  h.command_return();
  EXPECT_EQ(h.core.state(), State::kIdle);
  EXPECT_EQ(h.out.status.verdicts[1].result,
            static_cast<uint8_t>(ipc::CommandVerdict::kTemporarilyRejected));
  h.autopilot.link_ok = true;
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(h.core.state(), State::kLearn);
}

// A loop without SCHED_FIFO or locked memory has no bound on its latency: homeward-control
// must not take the vehicle (learn, return, start the mission, take authority, resume), and
// says so in ControlStatus, unless the operator chose rt.allow_non_rt (--allow-non-rt).
TEST(ControlCore, RefusesToFlyWithoutRealTimeUnlessAllowed) {
  Harness h{ControlConfig{}};
  h.rt_granted = false;
  for (auto c : {ipc::CommandType::kLearn, ipc::CommandType::kReturn,
                 ipc::CommandType::kStartMission, ipc::CommandType::kTakeAuthority}) {
    h.step(nullptr, {command(c)});
    EXPECT_EQ(h.core.state(), State::kIdle);
    EXPECT_FALSE(h.out.request_mode);
    const auto& v =
        h.out.status.verdicts[(h.out.status.verdict_count - 1) % ipc::ControlStatus::kVerdicts];
    EXPECT_EQ(v.result, static_cast<uint8_t>(ipc::CommandVerdict::kDenied));
  }
  EXPECT_EQ(h.out.status.rt_granted, 0u);
  h.step(nullptr, {command(ipc::CommandType::kReleaseToPilot)});
  EXPECT_EQ(h.core.state(), State::kManual) << "giving the vehicle to the pilot is always allowed";

  ControlConfig allowed;
  allowed.rt.allow_non_rt = true;
  Harness a{allowed};
  a.rt_granted = false;
  a.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(a.core.state(), State::kLearn);
  EXPECT_EQ(a.out.status.rt_granted, 0u) << "allowed, but still told";

  Harness g{ControlConfig{}};
  g.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(g.core.state(), State::kLearn);
  EXPECT_EQ(g.out.status.rt_granted, 1u);
}

TEST(ControlCore, StartMissionWaitsForTheTelemetryItAskedFor) {
  // Without GPS_RAW_INT homeward would never see GPS fail; without LOCAL_POSITION_NED it could
  // not map: the operator is told to try again, and the mission starts once the rates arrive.
  Harness h{ControlConfig{}};
  h.autopilot.telemetry_missing = 1u << 2;  // GPS_RAW_INT
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_FALSE(h.out.request_mode);
  ASSERT_GE(h.out.status.verdict_count, 1u);
  EXPECT_EQ(h.out.status.verdicts[0].result,
            static_cast<uint8_t>(ipc::CommandVerdict::kTemporarilyRejected));
  EXPECT_EQ(h.out.status.telemetry_missing, 1u << 2);
  EXPECT_NE(h.out.status.safety_flags & kFlagTelemetryMissing, 0u);
  h.autopilot.telemetry_missing = 0;
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_TRUE(h.out.request_mode);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kMission);
}

// The firmware's parameters in the telemetry, as the autopilot driver reads them.
void set_parameters(drivers::AutopilotTelemetry& ap,
                    std::vector<std::pair<const char*, float>> values, uint32_t generation) {
  const drivers::FirmwareParameterTable none;
  ap.parameters = none;
  for (const auto& [name, value] : values) {
    auto& e = ap.parameters.entries[ap.parameters.count++];
    std::strncpy(e.name, name, sizeof(e.name) - 1);
    e.value = value;
    e.state = drivers::ParameterState::kReceived;
  }
  ap.parameters.complete = true;
  ap.parameters.generation = generation;
}

uint8_t last_verdict(const Harness& h) {
  return h.out.status.verdicts[(h.out.status.verdict_count - 1) % ipc::ControlStatus::kVerdicts]
      .result;
}

TEST(ControlCore, StartMissionWaitsUntilTheFirmwaresParametersAreRead) {
  Harness h{ControlConfig{}};
  const drivers::FirmwareParameterTable reading;  // link up, reading under way
  h.autopilot.parameters = reading;
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_FALSE(h.out.request_mode);
  EXPECT_EQ(last_verdict(h), static_cast<uint8_t>(ipc::CommandVerdict::kTemporarilyRejected));
  set_parameters(h.autopilot, {{"GUID_OPTIONS", 0.0f}}, 1);
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_TRUE(h.out.request_mode);
}

TEST(ControlCore, ThrustAsThrustInGuidOptionsRefusesStartMissionAndLearn) {
  // GUID_OPTIONS bit 3: the firmware would fly homeward's climb rate (0.5 = hold) as a thrust.
  Harness h{ControlConfig{}};
  set_parameters(h.autopilot, {{"GUID_OPTIONS", 8.0f}, {"GUID_TIMEOUT", 3.0f}}, 1);
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_FALSE(h.out.request_mode);
  EXPECT_EQ(last_verdict(h), static_cast<uint8_t>(ipc::CommandVerdict::kDenied));
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(h.core.state(), State::kIdle);
  EXPECT_EQ(last_verdict(h), static_cast<uint8_t>(ipc::CommandVerdict::kDenied));
  EXPECT_NE(std::string(h.core.firmware().problem).find("GUID_OPTIONS 8"), std::string::npos)
      << h.core.firmware().problem;
  // The user clears the bit and the autopilot reboots: read again, flown.
  set_parameters(h.autopilot, {{"GUID_OPTIONS", 0.0f}, {"GUID_TIMEOUT", 3.0f}}, 2);
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  EXPECT_EQ(h.core.state(), State::kLearn);
}

TEST(ControlCore, TheFailsafeModeExcusedAndTheTiltLimitComeFromTheFirmware) {
  ControlConfig c;
  c.authority.fs_ekf_action = 1;  // configured LAND, but the firmware is set to ALT_HOLD
  Harness h{c};
  set_parameters(h.autopilot, {{"FS_EKF_ACTION", 2.0f}, {"ANGLE_MAX", 1500.0f}}, 1);
  h.step(nullptr);
  EXPECT_EQ(h.core.authority().failsafe_mode(), drivers::FlightMode::kAltitude);
  EXPECT_NEAR(h.core.firmware().max_tilt_rad, 15.0 * M_PI / 180.0, 1e-9)
      << "ANGLE_MAX 15 degrees is below homeward's own 0.30 rad";
  set_parameters(h.autopilot, {{"FS_EKF_ACTION", 3.0f}}, 2);
  h.step(nullptr, {command(ipc::CommandType::kStartMission)});
  EXPECT_EQ(last_verdict(h), static_cast<uint8_t>(ipc::CommandVerdict::kDenied))
      << "FS_EKF_ACTION 3 lands in GUIDED_NOGPS: the return would be landed";
}

TEST(ControlCore, GpsLossInAnOperatorHoldOfTheLearnPhaseStartsTheReturn) {
  Harness h{ControlConfig{}};
  h.step(nullptr, {command(ipc::CommandType::kLearn)});
  h.step(nullptr, {command(ipc::CommandType::kHold)});
  ASSERT_EQ(h.core.state(), State::kHold);
  EXPECT_EQ(h.out.mode.mode, drivers::FlightMode::kLoiter) << "the autopilot's own loiter";
  h.autopilot.gps_ok = false;
  for (int i = 0; i < 40 && h.core.state() == State::kHold; ++i) {
    h.step(nullptr);
  }
  EXPECT_EQ(h.core.state(), State::kReturn);
  EXPECT_EQ(h.transitions.back().cause, Cause::kGpsLost);
}

TEST(ControlCore, RecoveryFromHoldKeepsTheModeItHoldsWithoutAskingAgain) {
  Harness h{ControlConfig{}};
  start_return(h);
  for (int i = 0; i < 40 && h.core.state() == State::kReturn; ++i) {
    h.step(nullptr);  // perception stalls
  }
  ASSERT_EQ(h.core.state(), State::kHold);
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
  h.step(&s);
  EXPECT_EQ(h.core.state(), State::kReturn);
  EXPECT_FALSE(h.out.request_mode);
}

TEST(ControlCore, HoldBrakesBackToWhereItBeganAndLevelsOnlyWithoutAnEstimate) {
  Harness h{ControlConfig{}};
  start_return(h);
  // The operator holds at x = 0; the vehicle coasts on towards home (-x) at 3 m/s.
  auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, 10);
  h.step(&s, {command(ipc::CommandType::kHold)});
  ASSERT_EQ(h.core.state(), State::kHold);
  s = snapshot_at(Eigen::Vector3d(-1.5, 0.5, 0.0), 50.0, h.now, 10);
  h.step(&s);
  ASSERT_TRUE(h.out.send_setpoint);
  EXPECT_GT(h.out.setpoint.pitch_rad, 0.05) << "nose down towards +x: back to the hold point";
  EXPECT_GT(h.out.setpoint.roll_rad, 0.0) << "bank right (FLU roll > 0) back towards y = 0";
  // The trunk moves on to the next vertex (5 m towards home): the same point, re-expressed.
  s = snapshot_at(Eigen::Vector3d(3.5, 0.5, 0.0), 45.0, h.now, 9);
  h.step(&s);
  EXPECT_EQ(h.core.state(), State::kHold);
  EXPECT_GT(h.out.setpoint.pitch_rad, 0.05) << "still 1.5 m past the hold point";
  // Snapshots stop: no estimate left, level and no climb.
  for (int i = 0; i < 30; ++i) {
    h.step(nullptr);
  }
  EXPECT_DOUBLE_EQ(h.out.setpoint.roll_rad, 0.0);
  EXPECT_DOUBLE_EQ(h.out.setpoint.pitch_rad, 0.0);
  EXPECT_DOUBLE_EQ(h.out.setpoint.climb_rate_mps, 0.0);
}

TEST(ControlCore, AJumpToAVertexBehindOrFarAheadIsRejected) {
  for (uint64_t trunk : {12u, 3u}) {  // two vertices back; seven ahead, beyond the window
    SCOPED_TRACE(trunk);
    Harness h{ControlConfig{}};
    start_return(h);
    for (int i = 0; i < 30 && h.core.state() == State::kReturn; ++i) {
      auto s = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 50.0, h.now, trunk);
      h.step(&s);
    }
    EXPECT_EQ(h.core.state(), State::kHold);
    EXPECT_EQ(h.transitions.back().cause, Cause::kSnapshotJump);
  }
}

TEST(ControlCore, TheFirstPlacementOnTheRouteIsNotAJump) {
  // Perception searches the route after the return starts: its first return snapshots are not
  // placed (trunk 0, not localized); the placement that follows is anywhere on the route.
  Harness fresh{ControlConfig{}};
  fresh.autopilot.gps_ok = false;
  fresh.autopilot.mode = drivers::FlightMode::kAltitude;
  fresh.command_return();
  auto searching = snapshot_at(Eigen::Vector3d(0.0, 0.0, 0.0), 0.0, fresh.now, 0);
  searching.localized = false;
  searching.placed = 0;
  searching.window_count = 0;
  fresh.step(&searching);
  auto placed = snapshot_at(Eigen::Vector3d(1.0, 0.3, 0.0), 50.0, fresh.now, 130);
  for (int i = 0; i < 30; ++i) {
    placed.image_t_ns = fresh.now;
    fresh.step(&placed);
  }
  EXPECT_EQ(fresh.core.state(), State::kReturn);
  EXPECT_LT(fresh.out.status.snapshot_age_ms, 100.0) << "the placed snapshots are taken";
}

TEST(GimbalController, CommandsTheOrientationTheTrunkHad) {
  GimbalControllerConfig c;
  c.max_rate_rad_s = 100.0;
  GimbalController g(c);
  const CameraMount mount;
  // The live camera looks 0.2 rad further left than the trunk camera did: turn it right.
  GimbalJoints live;
  live.pitch = 0.3;
  live.yaw = 0.2;
  const Transform T_sv_leaf = T_sensor_vehicle(mount, live, 0.0, 0.0);
  GimbalJoints trunk;
  trunk.pitch = 0.3;
  const Transform T_sv_trunk = T_sensor_vehicle(mount, trunk, 0.0, 0.0);
  // Same vehicle pose: T_leaf_trunk = T_sv_leaf T_sv_trunk^-1.
  const Transform T_leaf_trunk = T_sv_leaf * T_sv_trunk.inverse();
  g.reset(live);
  const auto out = g.step(T_leaf_trunk, T_sv_leaf, 0.0, 0.0, 0.02);
  EXPECT_TRUE(out.valid);
  EXPECT_NEAR(out.joints.yaw, 0.0, 1e-9);
  EXPECT_NEAR(out.joints.pitch, 0.3, 1e-9);
  EXPECT_NEAR(out.orientation_error_rad, 0.2, 1e-9);
}

TEST(GimbalController, RespectsRateAndJointLimits) {
  GimbalControllerConfig c;
  c.max_rate_rad_s = 1.0;
  c.pitch_max_rad = 0.5;
  GimbalController g(c);
  g.reset(GimbalJoints{});
  const CameraMount mount;
  GimbalJoints level;
  const Transform T_sv = T_sensor_vehicle(mount, level, 0.0, 0.0);
  // The trunk camera looked 1 rad down: the command may move 0.02 rad per 20 ms step, up to 0.5.
  GimbalJoints down;
  down.pitch = 1.0;
  const Transform T_leaf_trunk = T_sv * T_sensor_vehicle(mount, down, 0.0, 0.0).inverse();
  auto out = g.step(T_leaf_trunk, T_sv, 0.0, 0.0, 0.02);
  EXPECT_NEAR(out.joints.pitch, 0.02, 1e-9);
  EXPECT_TRUE(out.limited);
  for (int i = 0; i < 100; ++i) {
    out = g.step(T_leaf_trunk, T_sv, 0.0, 0.0, 0.02);
  }
  EXPECT_NEAR(out.joints.pitch, 0.5, 1e-9);
}

// Before the controller knows where the gimbal is it commands nothing (the gimbal keeps its own
// stabilisation); from the measured joints on, the rate limit holds from the very first step.
TEST(GimbalController, NothingBeforeTheMeasuredJointsAndNoSnapFromThem) {
  GimbalControllerConfig c;
  c.max_rate_rad_s = 1.0;
  GimbalController g(c);
  const CameraMount mount;
  const Transform T_sv = T_sensor_vehicle(mount, GimbalJoints{}, 0.0, 0.0);
  GimbalJoints down;
  down.pitch = 1.0;
  const Transform T_leaf_trunk = T_sv * T_sensor_vehicle(mount, down, 0.0, 0.0).inverse();
  EXPECT_FALSE(g.step(T_leaf_trunk, T_sv, 0.0, 0.0, 0.02).valid);
  GimbalJoints measured;
  measured.pitch = 0.4;
  g.reset(measured);
  const auto out = g.step(T_leaf_trunk, T_sv, 0.0, 0.0, 0.02);
  ASSERT_TRUE(out.valid);
  EXPECT_NEAR(out.joints.pitch, 0.42, 1e-9) << "0.02 rad per 20 ms step from the measured 0.4";
}

TEST(ControlConfig, TheShippedDefaultsLoadAndAMisspeltKeyIsRejected) {
  const auto c = load_control_config(HOMEWARD_CONFIG_DIR "/control.yaml");
  EXPECT_EQ(c.rt.rate_hz, 50.0);
  EXPECT_EQ(c.autopilot.profile, drivers::AutopilotProfile::kArduPilot);
  const ConfigNode bad = ConfigNode::parse("follower: {speed_mpss: 3}\n", "bad.yaml");
  ControlConfig cc;
  cc.read(bad);
  EXPECT_THROW(bad.reject_unknown_keys(), ConfigError);
}

// config/control.yaml is homeward-control's settings as shipped: every key the process reads,
// with the code's defaults, so that reading the file and not reading it fly the same.
TEST(ControlConfig, TheShippedFileHoldsEveryKeyWithTheCodesDefaults) {
  const ConfigNode file = ConfigNode::load_file(HOMEWARD_CONFIG_DIR "/control.yaml");
  ControlConfig from_file;
  from_file.read(file);
  from_file.validate(file);
  file.reject_unknown_keys();
  const ConfigNode none = ConfigNode::parse("", "defaults");
  ControlConfig defaults;
  defaults.read(none);
  defaults.validate(none);
  const auto shipped = file.effective();
  const auto code = none.effective();
  EXPECT_GT(code.size(), 60u);
  for (const auto& [key, value] : code) {
    // The drivers' liveness timeouts are the safety section's (one knob): not in the file.
    if (key == "autopilot.link_timeout_s" || key == "gimbal.offline_timeout_s" ||
        key == "gimbal.status_timeout_s") {
      continue;
    }
    ASSERT_TRUE(shipped.count(key)) << key << " is missing from config/control.yaml";
    EXPECT_EQ(shipped.at(key), value) << key << ": config/control.yaml differs from the code";
  }
}

// One knob per concept: a driver's liveness timeout set apart from the safety monitor's is
// refused; the monitor's own becomes the driver's.
TEST(ControlConfig, TheLinksLivenessIsTheSafetySectionsAlone) {
  const ConfigNode two = ConfigNode::parse("autopilot: {link_timeout_s: 3.0}\n", "two.yaml");
  ControlConfig c;
  c.read(two);
  EXPECT_THROW(c.validate(two), ConfigError);
  const ConfigNode one = ConfigNode::parse("safety: {autopilot_timeout_s: 1.2}\n", "one.yaml");
  ControlConfig d;
  d.read(one);
  d.validate(one);
  EXPECT_EQ(d.autopilot.link_timeout_s, 1.2);
}

// Control's bound on a mode switch outlasts the driver's whole schedule: a release to the pilot
// while the driver's last attempt can still put the vehicle in GUIDED_NOGPS is refused.
TEST(ControlConfig, TheModeSwitchBoundOutlastsTheDriversSchedule) {
  EXPECT_GT(SafetyConfig{}.ack_timeout_s, mode_switch_schedule_s(drivers::AutopilotConfig{}));
  const ConfigNode short_bound = ConfigNode::parse("safety: {ack_timeout_s: 3.0}\n", "s.yaml");
  ControlConfig c;
  c.read(short_bound);
  EXPECT_THROW(c.validate(short_bound), ConfigError);
}

// The companion's example (deploy/jetson/control.yaml) loads and validates: the loop on its
// isolated core, the drivers' I/O threads beside it, below its priority.
TEST(ControlConfig, TheJetsonExampleLoadsWithTheDriversOffTheLoopsCore) {
  const auto c = load_control_config(HOMEWARD_CONFIG_DIR "/../deploy/jetson/control.yaml");
  EXPECT_EQ(c.rt.cpu, 3);
  EXPECT_EQ(c.autopilot.io_cpu, 2);
  EXPECT_LT(c.autopilot.io_priority, c.rt.priority);
  EXPECT_EQ(c.gimbal.bus, "socketcan:can0");
  EXPECT_EQ(c.flight_log_dir, "/var/log/homeward");
  EXPECT_EQ(c.authority.fs_ekf_action, 2) << "as the README sets FS_EKF_ACTION on the vehicle";
  const ConfigNode above = ConfigNode::parse("rt: {priority: 60}\n", "c.yaml");
  ControlConfig cc;
  cc.read(above);
  EXPECT_THROW(cc.validate(above), ConfigError) << "the autopilot's I/O at 70 above a loop at 60";
}

}  // namespace
}  // namespace homeward::control
