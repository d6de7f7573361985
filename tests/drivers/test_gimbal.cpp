// The gimbal over DroneCAN: pure link logic with a fake clock, then the driver thread against a
// simulated gimbal on the userspace CAN bus.

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/can/userspace_can_bus.hpp"
#include "homeward/drivers/dronecan/messages.hpp"
#include "homeward/drivers/gimbal/gimbal_driver.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"

namespace homeward {
namespace {

using namespace drivers;
using namespace drivers::dronecan;

template <class M>
TransferFrames frames_of(const M& m, uint8_t node, uint8_t tid) {
  uint8_t payload[32];
  const std::size_t len = m.serialize(payload);
  return encode_transfer(24, M::kId, node, tid, M::kSignature, payload, len);
}

void feed(GimbalLink& link, const TransferFrames& frames, int64_t t) {
  for (std::size_t i = 0; i < frames.count; ++i) {
    link.on_frame(frames.frames[i], t);
  }
}

TEST(GimbalJoints, QuaternionRoundTripAndFrdConvention) {
  float q[4];
  joints_to_quaternion_xyzw(0.1, 0.4, -0.7, q);
  double r = 0, p = 0, y = 0;
  quaternion_xyzw_to_joints(q, r, p, y);
  EXPECT_NEAR(r, 0.1, 1e-6);
  EXPECT_NEAR(p, 0.4, 1e-6);
  EXPECT_NEAR(y, -0.7, 1e-6);
  // Camera tilted down by 0.5 rad (FLU pitch +0.5) is FRD pitch -0.5: a rotation about FRD y
  // with negative angle, quaternion y = sin(-0.25).
  joints_to_quaternion_xyzw(0.0, 0.5, 0.0, q);
  EXPECT_NEAR(q[1], std::sin(-0.25), 1e-6);
  EXPECT_NEAR(q[3], std::cos(0.25), 1e-6);
}

TEST(GimbalLink, OfflineExactlyAfterTheTimeoutWithoutNodeStatus) {
  GimbalConfig config;
  config.gimbal_node_id = 20;
  config.offline_timeout_s = 3.0;
  GimbalLink link(config);
  EXPECT_FALSE(link.state(0).online);
  NodeStatus ns;
  feed(link, frames_of(ns, 20, 0), kNsPerSecond);
  EXPECT_TRUE(link.state(kNsPerSecond).online);
  EXPECT_TRUE(link.state(4 * kNsPerSecond).online) << "exactly at the timeout: still online";
  EXPECT_FALSE(link.state(4 * kNsPerSecond + 1).online);
}

TEST(GimbalLink, StatusGivesJointAnglesAndOthersNodesAreIgnored) {
  GimbalConfig config;
  config.gimbal_node_id = 20;
  GimbalLink link(config);
  GimbalStatus s;
  joints_to_quaternion_xyzw(0.0, 0.3, 0.2, s.camera_orientation_in_body_frame_xyzw.data());
  feed(link, frames_of(s, 21, 0), 0);  // another node
  EXPECT_FALSE(link.state(0).status_received);
  feed(link, frames_of(s, 20, 1), 0);
  const GimbalState st = link.state(0);
  ASSERT_TRUE(st.status_received);
  EXPECT_NEAR(st.pitch_rad, 0.3, 2e-3) << "float16 carries about 3 decimal digits";
  EXPECT_NEAR(st.yaw_rad, 0.2, 2e-3);
}

TEST(GimbalLink, OnlyTheGimbalsOwnNodeStatusKeepsItOnline) {
  // Learning the id: the flight controller's (node 1) and an ESC's (node 60) NodeStatus arrive
  // first, and must not make a gimbal that never spoke look alive.
  GimbalConfig config;
  config.learn_gimbal_node_id = true;
  GimbalLink link(config);
  NodeStatus ns;
  feed(link, frames_of(ns, 1, 0), 0);
  feed(link, frames_of(ns, 60, 0), 0);
  EXPECT_FALSE(link.state(0).online);
  GimbalStatus s;
  feed(link, frames_of(s, 20, 0), kNsPerMs);
  EXPECT_EQ(link.state(kNsPerMs).gimbal_node_id, 20);
  feed(link, frames_of(ns, 1, 1), 2 * kNsPerMs);
  EXPECT_FALSE(link.state(2 * kNsPerMs).online) << "still not the gimbal's own";
  feed(link, frames_of(ns, 20, 1), 3 * kNsPerMs);
  EXPECT_TRUE(link.state(3 * kNsPerMs).online);
  // The gimbal dies; the flight controller's heartbeat goes on.
  for (int i = 0; i < 5; ++i) {
    feed(link, frames_of(ns, 1, static_cast<uint8_t>(2 + i)), (1 + i) * kNsPerSecond);
  }
  EXPECT_FALSE(link.state(5 * kNsPerSecond).online);
}

TEST(GimbalLink, TheAttitudeStatusHasItsOwnStalenessLimit) {
  GimbalConfig config;
  config.gimbal_node_id = 20;
  config.status_timeout_s = 0.5;
  GimbalLink link(config);
  EXPECT_FALSE(link.state(0).status_fresh) << "no joints before the first Status";
  GimbalStatus s;
  feed(link, frames_of(s, 20, 0), 0);
  EXPECT_TRUE(link.state(kNsPerSecond / 2).status_fresh);
  NodeStatus ns;
  feed(link, frames_of(ns, 20, 0), kNsPerSecond);
  const GimbalState st = link.state(kNsPerSecond);
  EXPECT_TRUE(st.online) << "NodeStatus alive";
  EXPECT_FALSE(st.status_fresh) << "but the attitude it reported is a second old";
}

TEST(GimbalConfig, NodeIdZeroIsRefusedUnlessLearningIsAskedFor) {
  const ConfigNode zero =
      ConfigNode::parse("gimbal_node_id: 0\nlearn_gimbal_node_id: false\n", "g.yaml");
  GimbalConfig c;
  c.read(zero);
  EXPECT_THROW(c.validate(zero), ConfigError);
  const ConfigNode learn =
      ConfigNode::parse("gimbal_node_id: 0\nlearn_gimbal_node_id: true\n", "g.yaml");
  GimbalConfig l;
  l.read(learn);
  EXPECT_NO_THROW(l.validate(learn));
}

TEST(GimbalLink, CommandsAtTheRateWhileFreshNothingOtherwise) {
  GimbalConfig config;
  config.command_rate_hz = 50;
  config.command_max_age_s = 0.2;
  GimbalLink link(config);
  can_frame out[GimbalLink::kMaxFramesOut];
  int commands = 0;
  int node_status = 0;
  auto count = [&](std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const uint16_t type = static_cast<uint16_t>((out[i].can_id >> 8) & 0xFFFF);
      const bool end = (out[i].data[out[i].can_dlc - 1] & 0x40) != 0;
      commands += type == AngularCommand::kId && end;
      node_status += type == NodeStatus::kId;
    }
  };
  for (int64_t t = 0; t < kNsPerSecond; t += kNsPerMs) {
    count(link.produce(t, out));
  }
  EXPECT_EQ(commands, 0) << "learn phase: no command, the gimbal stabilises itself";
  EXPECT_EQ(node_status, 1);
  GimbalCommand cmd;
  cmd.t_ns = kNsPerSecond;
  cmd.pitch_rad = 0.4;
  link.set_command(cmd);
  for (int64_t t = kNsPerSecond; t < 2 * kNsPerSecond; t += kNsPerMs) {
    count(link.produce(t, out));
  }
  EXPECT_EQ(commands, 11) << "fresh for 200 ms at 50 Hz";
  EXPECT_EQ(node_status, 2);
  // The I/O thread sleeps until next_due_ns(): with the command stale, nothing is due before
  // the next NodeStatus (a past due time had it spin at SCHED_FIFO).
  EXPECT_EQ(link.next_due_ns(), 2 * kNsPerSecond) << "the next NodeStatus, not a stale command";
}

TEST(GimbalDriver, FollowsASimulatedGimbalOnTheUserspaceBus) {
  UserspaceCanHub hub(::testing::TempDir() + "homeward-gimbal-" + std::to_string(getpid()) +
                      ".sock");
  std::atomic<bool> stop{false};
  std::atomic<bool> silent{false};
  std::atomic<int> commands_seen{0};
  std::thread gimbal([&] {
    auto bus = open_can_transport("ucan:" + hub.path());
    TransferReceiver rx;
    rx.accept(AngularCommand::kId, AngularCommand::kSignature);
    GimbalStatus status;
    uint8_t tid = 0;
    int64_t next = 0;
    while (!stop) {
      can_frame f{};
      Transfer t;
      if (bus->receive(f, 2) == 1 && rx.on_frame(f, monotonic_now_ns(), t)) {
        AngularCommand cmd;
        if (cmd.deserialize(t.payload.data(), t.length)) {
          status.camera_orientation_in_body_frame_xyzw = cmd.quaternion_xyzw;  // instant gimbal
          ++commands_seen;
        }
      }
      if (monotonic_now_ns() >= next && !silent) {
        next = monotonic_now_ns() + 100 * kNsPerMs;
        for (const auto& fr : {frames_of(NodeStatus{}, 20, tid), frames_of(status, 20, tid)}) {
          for (std::size_t i = 0; i < fr.count; ++i) {
            bus->send(fr.frames[i]);
          }
        }
        tid = static_cast<uint8_t>((tid + 1) & 31);
      }
    }
  });
  GimbalConfig config;
  config.bus = "ucan:" + hub.path();
  config.offline_timeout_s = 0.5;
  GimbalDriver driver(config);
  driver.start();
  GimbalState state;
  const int64_t deadline = monotonic_now_ns() + 5 * kNsPerSecond;
  while (monotonic_now_ns() < deadline) {
    GimbalCommand cmd;
    cmd.t_ns = monotonic_now_ns();
    cmd.pitch_rad = 0.35;
    cmd.yaw_rad = -0.2;
    driver.push_command(cmd);
    usleep(20000);
    if (driver.latest_state(state) && state.online && std::abs(state.pitch_rad - 0.35) < 2e-3) {
      break;
    }
  }
  EXPECT_TRUE(state.online);
  EXPECT_NEAR(state.pitch_rad, 0.35, 2e-3);
  EXPECT_NEAR(state.yaw_rad, -0.2, 2e-3);
  EXPECT_GT(commands_seen.load(), 0);
  // The gimbal's NodeStatus stops: offline after the configured timeout.
  silent = true;
  usleep(800000);
  for (int i = 0; i < 10; ++i) {
    driver.latest_state(state);
    usleep(10000);
  }
  EXPECT_FALSE(state.online);
  driver.stop();
  stop = true;
  gimbal.join();
}

}  // namespace
}  // namespace homeward
