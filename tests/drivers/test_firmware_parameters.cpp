// Reading the firmware's parameters at link-up, against a fake autopilot that answers
// PARAM_REQUEST_READ from its own parameter store as ArduPilot (values cast to float) or PX4
// (integers byte for byte) does: what a user who tuned the firmware would see go wrong if
// homeward assumed the defaults instead (a climb twice as fast as commanded, a hover thrust
// that sinks the vehicle), and what happens when an answer never comes.

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/autopilot/firmware_parameters.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "link_wire.hpp"

namespace homeward {
namespace {

using namespace drivers;
using namespace drivers::mavlink;

int64_t ms(int64_t v) { return v * kNsPerMs; }

struct StoredParameter {
  float value = 0.0f;
  uint8_t type = 9;  // MAV_PARAM_TYPE_REAL32
};

// Answers each PARAM_REQUEST_READ by name from `store`; `ignore` counts requests left unanswered
// (lost on the wire) before it answers; names not in the store are never answered, as a firmware
// without that parameter does not.
struct ParameterAutopilot {
  Encoder encoder{1, 1};
  Parser parser;
  bool px4 = false;
  std::map<std::string, StoredParameter> store;
  int ignore = 0;
  int64_t next_heartbeat_ns = 0;
  bool level_flight = false;  // VFR_HUD at 50 Hz, climb 0: a fresh vertical speed
  std::vector<std::string> requests;

  void take(const uint8_t* data, std::size_t n, std::vector<uint8_t>& reply) {
    parser.push(data, n);
    Frame f;
    while (parser.next(f)) {
      ParamRequestRead r;
      if (!decode(f, r)) {
        continue;
      }
      const std::string name(r.param_id, strnlen(r.param_id, sizeof(r.param_id)));
      requests.push_back(name);
      const auto it = store.find(name);
      if (ignore > 0) {
        --ignore;
        continue;
      }
      if (it == store.end()) {
        continue;
      }
      ParamValue v;
      std::memcpy(v.param_id, r.param_id, sizeof(v.param_id));
      v.param_type = it->second.type;
      v.param_count = static_cast<uint16_t>(store.size());
      if (px4 && it->second.type == 6) {
        const auto i = static_cast<int32_t>(it->second.value);
        std::memcpy(&v.param_value, &i, sizeof(i));  // PARAM_ENCODE_BYTEWISE
      } else {
        v.param_value = it->second.value;
      }
      put(v, reply);
    }
  }
  template <class M>
  void put(const M& m, std::vector<uint8_t>& out) {
    test::append_frame(encoder, m, out);
  }
  void stream(int64_t now_ns, std::vector<uint8_t>& out) {
    if (level_flight && now_ns % ms(20) == 0) {
      put(VfrHud{}, out);
    }
    if (now_ns < next_heartbeat_ns) {
      return;
    }
    Heartbeat hb;
    hb.type = kMavTypeQuadrotor;
    hb.autopilot = px4 ? kMavAutopilotPx4 : kMavAutopilotArdupilotmega;
    put(hb, out);
    next_heartbeat_ns = now_ns + kNsPerSecond;
  }
};

AutopilotConfig config_for(AutopilotProfile profile) {
  AutopilotConfig c;
  c.profile = profile;
  c.telemetry.request = false;  // only the parameters on the wire
  return c;
}

struct Wire : test::LinkWire<ParameterAutopilot> {
  explicit Wire(AutopilotProfile profile) : LinkWire(config_for(profile)) {
    ap.px4 = profile == AutopilotProfile::kPx4;
  }
  FirmwareParameterTable table() const { return link.telemetry(t).parameters; }
  // The thrust a climb-rate setpoint goes out with.
  float thrust_for_climb(double climb_mps) {
    AttitudeSetpoint sp;
    sp.t_ns = t;
    sp.climb_rate_mps = climb_mps;
    link.set_setpoint(sp);
    run_until(t + ms(40));
    return link.last_thrust();
  }
};

std::map<std::string, StoredParameter> ardupilot_defaults() {
  return {{"WPNAV_SPEED_UP", {250}}, {"WPNAV_SPEED_DN", {150}}, {"WPNAV_ACCEL_Z", {100}},
          {"GUID_TIMEOUT", {3}},     {"GUID_OPTIONS", {0}},     {"ANGLE_MAX", {3000}},
          {"FS_EKF_ACTION", {1}},    {"FS_EKF_THRESH", {0.8f}}};
}

TEST(FirmwareParameters, EveryParameterIsReadByNameAtLinkUp) {
  Wire w(AutopilotProfile::kArduPilot);
  w.ap.store = ardupilot_defaults();
  w.ap.store["ANGLE_MAX"].value = 2500;
  w.run_until(ms(1000));
  const FirmwareParameterTable t = w.table();
  ASSERT_TRUE(t.complete);
  EXPECT_EQ(t.count, 8);
  EXPECT_EQ(w.ap.requests.size(), 8u) << "each asked for once";
  for (std::size_t i = 0; i < t.count; ++i) {
    EXPECT_EQ(t.entries[i].state, ParameterState::kReceived) << t.entries[i].name;
  }
  EXPECT_EQ(parameter_value(t, "ANGLE_MAX"), 2500.0f);
  EXPECT_EQ(parameter_value(t, "FS_EKF_THRESH"), 0.8f);
}

TEST(FirmwareParameters, TheClimbRateThrustMapsToIsTheFirmwaresWpnavSpeed) {
  // A user who raised WPNAV_SPEED_UP to 500 cm/s for faster mission climbs: thrust 1 now means
  // 5 m/s, so homeward's 2.5 m/s must go out as 0.75, not as the 1.0 the default would give
  // (which would climb at twice the rate homeward asked for).
  Wire w(AutopilotProfile::kArduPilot);
  w.ap.store = ardupilot_defaults();
  w.ap.store["WPNAV_SPEED_UP"].value = 500;
  w.ap.store["WPNAV_SPEED_DN"].value = 300;
  w.run_until(ms(1000));
  ASSERT_TRUE(w.table().complete);
  EXPECT_NEAR(w.thrust_for_climb(2.5), 0.75, 1e-6);
  EXPECT_NEAR(w.thrust_for_climb(-1.5), 0.25, 1e-6);
  EXPECT_NEAR(w.thrust_for_climb(0.0), 0.5, 1e-6);
}

TEST(FirmwareParameters, ALostRequestIsRetriedAndOneNeverAnsweredIsNamedMissing) {
  Wire w(AutopilotProfile::kArduPilot);
  w.ap.store = ardupilot_defaults();
  w.ap.store.erase("WPNAV_SPEED_UP");  // a firmware without it: never answered
  w.ap.ignore = 3;                     // and the first three requests lost
  w.run_until(ms(500));
  EXPECT_FALSE(w.table().complete) << "still asking";
  w.run_until(ms(5000));
  const FirmwareParameterTable t = w.table();
  ASSERT_TRUE(t.complete);
  for (std::size_t i = 0; i < t.count; ++i) {
    const bool absent = std::string(t.entries[i].name) == "WPNAV_SPEED_UP";
    EXPECT_EQ(t.entries[i].state, absent ? ParameterState::kMissing : ParameterState::kReceived)
        << t.entries[i].name;
  }
  const auto asked = std::count(w.ap.requests.begin(), w.ap.requests.end(), "WPNAV_SPEED_UP");
  EXPECT_EQ(asked, AutopilotConfig{}.command_attempts) << "asked for on every attempt";
  // The configured 2.5 m/s stands in for it: a full climb is thrust 1.
  EXPECT_NEAR(w.thrust_for_climb(2.5), 1.0, 1e-6);
}

TEST(FirmwareParameters, Px4IntegersArriveByteForByteAndItsHoverThrustIsUsed) {
  Wire w(AutopilotProfile::kPx4);
  w.ap.store = {{"COM_OF_LOSS_T", {1.0f}},    {"COM_OBL_RC_ACT", {5, 6}},
                {"COM_POSCTL_NAVL", {2, 6}},  {"MPC_THR_HOVER", {0.38f}},
                {"MPC_Z_VEL_MAX_UP", {3.0f}}, {"MPC_Z_VEL_MAX_DN", {1.5f}}};
  w.run_until(ms(1000));
  const FirmwareParameterTable t = w.table();
  ASSERT_TRUE(t.complete);
  EXPECT_EQ(parameter_value(t, "COM_OBL_RC_ACT"), 5.0f) << "an INT32 decoded from its bytes";
  EXPECT_EQ(parameter_value(t, "COM_POSCTL_NAVL"), 2.0f);
  EXPECT_EQ(parameter_value(t, "MPC_THR_HOVER"), 0.38f);
  // Level, no vertical speed known: the thrust is the hover thrust read, not the configured 0.5.
  EXPECT_NEAR(w.thrust_for_climb(0.0), 0.38, 1e-6);
}

// A PX4 airframe tuned to climb at most 1 m/s (MPC_Z_VEL_MAX_UP): homeward's vertical loop
// asks for no faster a climb in offboard, whatever its follower wants.
TEST(FirmwareParameters, Px4sVerticalSpeedLimitsBoundTheClimbHomewardFlies) {
  const auto thrust_for = [](float max_up, double climb_mps) {
    Wire w(AutopilotProfile::kPx4);
    w.ap.level_flight = true;
    w.ap.store = {
        {"MPC_THR_HOVER", {0.5f}}, {"MPC_Z_VEL_MAX_UP", {max_up}}, {"MPC_Z_VEL_MAX_DN", {1.0f}}};
    w.run_until(ms(1000));
    EXPECT_EQ(parameter_value(w.table(), "MPC_Z_VEL_MAX_UP"), max_up);
    return w.thrust_for_climb(climb_mps);
  };
  EXPECT_NEAR(thrust_for(1.0f, 5.0), thrust_for(1.0f, 1.0), 1e-6) << "5 m/s flown as 1 m/s";
  EXPECT_GT(thrust_for(3.0f, 5.0), thrust_for(1.0f, 5.0) + 0.1) << "a faster airframe climbs";
  EXPECT_GT(thrust_for(1.0f, 1.0), 0.5) << "within the limit the loop still climbs";
}

TEST(FirmwareParameters, AreReadAgainAfterTheAutopilotReboots) {
  Wire w(AutopilotProfile::kArduPilot);
  w.ap.store = ardupilot_defaults();
  w.run_until(ms(1000));
  const uint32_t first = w.table().generation;
  ASSERT_TRUE(w.table().complete);
  // The autopilot reboots (its heartbeats stop for longer than the link timeout) with a new
  // value: homeward reads it again and maps thrust by it.
  w.ap.next_heartbeat_ns = w.t + ms(3000);
  w.ap.store["WPNAV_SPEED_UP"].value = 500;
  w.run_until(w.t + ms(4500));
  EXPECT_GT(w.table().generation, first);
  ASSERT_TRUE(w.table().complete);
  EXPECT_EQ(parameter_value(w.table(), "WPNAV_SPEED_UP"), 500.0f);
  EXPECT_EQ(w.ap.requests.size(), 16u);
}

TEST(FirmwareParameters, ANonFiniteValueIsNotTakenAndTheParameterIsAskedAgain) {
  FirmwareParameters p(AutopilotProfile::kArduPilot, 1, 1, 0.5, 3);
  p.restart(0);
  ParamValue v;
  std::memcpy(v.param_id, "GUID_TIMEOUT", 12);
  v.param_type = 9;
  v.param_value = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(p.on_value(v));
  EXPECT_FALSE(p.value("GUID_TIMEOUT").has_value());
  v.param_value = 3.0f;
  EXPECT_TRUE(p.on_value(v));
  EXPECT_EQ(p.value("GUID_TIMEOUT"), 3.0f);
}

}  // namespace
}  // namespace homeward
