#include "homeward/hil/sitl_json.hpp"

#include <cstdio>
#include <cstring>

#include "homeward/common/camera_mount.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"

namespace homeward::hil {

bool parse_servo_packet(const uint8_t* data, std::size_t n, SitlServoPacket& out) {
  if (n < SitlServoPacket::kSize) {
    return false;
  }
  uint16_t magic = 0;
  std::memcpy(&magic, data, 2);  // x86 and ARM companions are little endian, as SITL writes
  if (magic != SitlServoPacket::kMagic) {
    return false;
  }
  std::memcpy(&out.frame_rate, data + 2, 2);
  std::memcpy(&out.frame_count, data + 4, 4);
  std::memcpy(out.pwm, data + 8, 32);
  return out.frame_rate > 0;
}

std::size_t write_servo_packet(const SitlServoPacket& p, uint8_t* out) {
  const uint16_t magic = SitlServoPacket::kMagic;
  std::memcpy(out, &magic, 2);
  std::memcpy(out + 2, &p.frame_rate, 2);
  std::memcpy(out + 4, &p.frame_count, 4);
  std::memcpy(out + 8, p.pwm, 32);
  return SitlServoPacket::kSize;
}

SitlState sitl_state_of(const VehicleTruth& t, const Eigen::Vector3d& f_flu, double ts) {
  SitlState s;
  s.timestamp_s = ts;
  s.gyro_frd = drivers::flu_to_frd(t.rates_flu);
  s.accel_frd = drivers::flu_to_frd(f_flu);
  s.p_ned = drivers::enu_to_ned(t.p_enu);
  s.v_ned = drivers::enu_to_ned(t.v_enu);
  const drivers::Euler e =
      drivers::attitude_enu_flu_to_ned_frd(rotation_from_euler(t.roll, t.pitch, t.yaw));
  s.roll = e.roll;
  s.pitch = e.pitch;
  s.yaw = e.yaw;
  return s;
}

std::string format_state(const SitlState& s) {
  char line[512];
  auto v = [](const Eigen::Vector3d& x, char* buf, std::size_t n) {
    std::snprintf(buf, n, "[%.6f,%.6f,%.6f]", x.x(), x.y(), x.z());
    return buf;
  };
  char g[96], a[96], p[96], vel[96];
  std::snprintf(line, sizeof(line),
                "{\"timestamp\":%.6f,\"imu\":{\"gyro\":%s,\"accel_body\":%s},\"position\":%s,"
                "\"velocity\":%s,\"attitude\":[%.6f,%.6f,%.6f]}\n",
                s.timestamp_s, v(s.gyro_frd, g, sizeof(g)), v(s.accel_frd, a, sizeof(a)),
                v(s.p_ned, p, sizeof(p)), v(s.v_ned, vel, sizeof(vel)), s.roll, s.pitch, s.yaw);
  return line;
}

}  // namespace homeward::hil
