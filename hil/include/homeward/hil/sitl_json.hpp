#pragma once
// ArduPilot SITL's JSON physics interface (libraries/SITL/SIM_JSON.cpp), both directions:
// each physics step SITL sends a binary servo packet (uint16 magic 18458, uint16 frame_rate,
// uint32 frame_count, uint16 pwm[16], little endian) and waits for one line of compact JSON
// with the vehicle's state: timestamp (s), imu {gyro (rad/s, body FRD), accel_body (specific
// force, m/s^2, body FRD: [0, 0, -9.81] at rest)}, position and velocity (NED, m and m/s from
// the home point) and attitude (roll, pitch, yaw of FRD in NED, rad). Its parser rejects
// spaces after commas, so the line is written without any.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>

#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {

struct SitlServoPacket {
  static constexpr uint16_t kMagic = 18458;
  static constexpr std::size_t kSize = 40;
  uint16_t frame_rate = 0;
  uint32_t frame_count = 0;
  uint16_t pwm[16] = {};
};

/// False for a datagram that is not a servo packet (wrong size or magic).
bool parse_servo_packet(const uint8_t* data, std::size_t n, SitlServoPacket& out);
/// The packet's bytes, for tests (SITL's side).
std::size_t write_servo_packet(const SitlServoPacket& packet, uint8_t* out);

struct SitlState {
  double timestamp_s = 0.0;
  Eigen::Vector3d gyro_frd{0.0, 0.0, 0.0};
  Eigen::Vector3d accel_frd{0.0, 0.0, -9.80665};
  Eigen::Vector3d p_ned{0.0, 0.0, 0.0};
  Eigen::Vector3d v_ned{0.0, 0.0, 0.0};
  double roll = 0.0, pitch = 0.0, yaw = 0.0;  // FRD in NED
};

/// The state of the bench's vehicle as SITL wants it (from ENU/FLU).
SitlState sitl_state_of(const VehicleTruth& truth, const Eigen::Vector3d& specific_force_flu,
                        double timestamp_s);
/// The reply line, newline-terminated.
std::string format_state(const SitlState& state);

}  // namespace homeward::hil
