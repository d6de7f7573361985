#include "homeward/drivers/dronecan/messages.hpp"

#include "homeward/drivers/dronecan/float16.hpp"

namespace homeward::drivers::dronecan {
namespace {

void put_half(uint8_t* p, float v) {
  const uint16_t h = float_to_half(v);
  p[0] = static_cast<uint8_t>(h);
  p[1] = static_cast<uint8_t>(h >> 8);
}

float get_half(const uint8_t* p) {
  return half_to_float(static_cast<uint16_t>(p[0] | (p[1] << 8)));
}

}  // namespace

std::size_t NodeStatus::serialize(uint8_t* out) const {
  for (int i = 0; i < 4; ++i) {
    out[i] = static_cast<uint8_t>(uptime_sec >> (8 * i));
  }
  out[4] = static_cast<uint8_t>(((health & 0x3) << 6) | ((mode & 0x7) << 3) | (sub_mode & 0x7));
  out[5] = static_cast<uint8_t>(vendor_specific_status_code);
  out[6] = static_cast<uint8_t>(vendor_specific_status_code >> 8);
  return kMaxLength;
}

bool NodeStatus::deserialize(const uint8_t* in, std::size_t length) {
  if (length != kMaxLength) {
    return false;
  }
  uptime_sec = static_cast<uint32_t>(in[0]) | (static_cast<uint32_t>(in[1]) << 8) |
               (static_cast<uint32_t>(in[2]) << 16) | (static_cast<uint32_t>(in[3]) << 24);
  health = static_cast<uint8_t>(in[4] >> 6);
  mode = static_cast<uint8_t>((in[4] >> 3) & 0x7);
  sub_mode = static_cast<uint8_t>(in[4] & 0x7);
  vendor_specific_status_code = static_cast<uint16_t>(in[5] | (in[6] << 8));
  return true;
}

std::size_t AngularCommand::serialize(uint8_t* out) const {
  out[0] = gimbal_id;
  out[1] = mode;
  for (int i = 0; i < 4; ++i) {
    put_half(out + 2 + 2 * i, quaternion_xyzw[static_cast<std::size_t>(i)]);
  }
  return kMaxLength;
}

bool AngularCommand::deserialize(const uint8_t* in, std::size_t length) {
  if (length != kMaxLength) {
    return false;
  }
  gimbal_id = in[0];
  mode = in[1];
  for (int i = 0; i < 4; ++i) {
    quaternion_xyzw[static_cast<std::size_t>(i)] = get_half(in + 2 + 2 * i);
  }
  return true;
}

std::size_t GimbalStatus::serialize(uint8_t* out) const {
  out[0] = gimbal_id;
  out[1] = mode;
  for (int i = 0; i < 4; ++i) {
    put_half(out + 2 + 2 * i, camera_orientation_in_body_frame_xyzw[static_cast<std::size_t>(i)]);
  }
  const uint8_t n = covariance_count > 9 ? 9 : covariance_count;
  for (uint8_t i = 0; i < n; ++i) {
    put_half(out + 10 + 2 * i, covariance[i]);  // tail array: no length prefix
  }
  return 10u + 2u * n;
}

bool GimbalStatus::deserialize(const uint8_t* in, std::size_t length) {
  if (length < 10 || length > kMaxLength || (length - 10) % 2 != 0) {
    return false;
  }
  gimbal_id = in[0];
  mode = in[1];
  for (int i = 0; i < 4; ++i) {
    camera_orientation_in_body_frame_xyzw[static_cast<std::size_t>(i)] = get_half(in + 2 + 2 * i);
  }
  covariance_count = static_cast<uint8_t>((length - 10) / 2);
  for (uint8_t i = 0; i < covariance_count; ++i) {
    covariance[i] = get_half(in + 10 + 2 * i);
  }
  return true;
}

}  // namespace homeward::drivers::dronecan
