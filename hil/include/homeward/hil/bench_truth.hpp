#pragma once
// The bench's ground truth, published by homeward-hil at the control rate for the mission
// runner's report (never read by perception or control: it is what they must not know).

#include <cstdint>

#include "homeward/ipc/topics.hpp"

namespace homeward::hil {

struct BenchTruth {
  static constexpr uint16_t kVersion = 1;
  static constexpr std::size_t kEventText = 96;

  uint16_t version = kVersion;
  uint8_t autopilot_mode = 0;  // drivers::FlightMode
  bool gps_ok = true;
  bool armed = false;
  bool landed = true;
  bool mission_complete = false;
  bool in_failsafe = false;
  bool collided = false;
  uint8_t event_count = 0;  // autopilot events since the last sample (at most 2 carried)
  uint8_t event_failsafe[2] = {};
  uint32_t mode_commands = 0;  // DO_SET_MODE commands the simulated autopilot received
  int64_t t_ns = 0;
  int64_t start_ns = 0;  // the scenario's time 0 (faults and GPS cues count from it)
  double p_enu[3] = {};
  double v_enu[3] = {};
  double rpy[3] = {};
  double q_world_sensor[4] = {1.0, 0.0, 0.0, 0.0};  // w, x, y, z
  double gimbal_joints[3] = {};
  double touchdown_speed_mps = 0.0;
  uint64_t frames_rendered = 0;
  char events[2][kEventText] = {};
};

namespace topics {
inline constexpr ipc::Topic kBenchTruth{"homeward", "hil", "BenchTruth"};
}  // namespace topics

}  // namespace homeward::hil
