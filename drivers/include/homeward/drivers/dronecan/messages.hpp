#pragma once
// The DroneCAN messages the gimbal driver speaks, from the DSDL definitions:
//   uavcan.protocol.NodeStatus (341), uavcan.equipment.camera_gimbal.AngularCommand (1040),
//   uavcan.equipment.camera_gimbal.Status (1044).
// Serialisation per the DSDL rules: bit fields packed from the most significant bit, multi-byte
// values little-endian, float16 as IEEE half, and the tail array optimisation (a last dynamic
// array of 8-bit-or-wider elements has no length prefix).

#include <array>
#include <cstddef>
#include <cstdint>

namespace homeward::drivers::dronecan {

struct NodeStatus {
  static constexpr uint16_t kId = 341;
  static constexpr uint64_t kSignature = 0x0F0868D0C1A7C6F1ull;
  static constexpr std::size_t kMaxLength = 7;
  static constexpr int64_t kOfflineTimeoutNs = 3'000'000'000;  // spec: OFFLINE_TIMEOUT_MS
  static constexpr uint8_t kHealthOk = 0, kHealthWarning = 1, kHealthError = 2, kHealthCritical = 3;
  static constexpr uint8_t kModeOperational = 0, kModeInitialization = 1, kModeMaintenance = 2,
                           kModeSoftwareUpdate = 3, kModeOffline = 7;

  uint32_t uptime_sec = 0;
  uint8_t health = 0;    // 2 bits
  uint8_t mode = 0;      // 3 bits
  uint8_t sub_mode = 0;  // 3 bits
  uint16_t vendor_specific_status_code = 0;

  std::size_t serialize(uint8_t* out) const;
  bool deserialize(const uint8_t* in, std::size_t length);
};

/// Quaternions are (x, y, z, w) as DroneCAN orders them.
struct AngularCommand {
  static constexpr uint16_t kId = 1040;
  static constexpr uint64_t kSignature = 0x4AF6E57B2B2BE29Cull;
  static constexpr std::size_t kMaxLength = 10;
  static constexpr uint8_t kModeAngularVelocity = 0, kModeOrientationFixedFrame = 1,
                           kModeOrientationBodyFrame = 2, kModeGeoPoi = 3;

  uint8_t gimbal_id = 0;
  uint8_t mode = kModeOrientationBodyFrame;
  std::array<float, 4> quaternion_xyzw{0.0f, 0.0f, 0.0f, 1.0f};

  std::size_t serialize(uint8_t* out) const;
  bool deserialize(const uint8_t* in, std::size_t length);
};

struct GimbalStatus {
  static constexpr uint16_t kId = 1044;
  static constexpr uint64_t kSignature = 0xB9F127865BE0D61Eull;
  static constexpr std::size_t kMaxLength = 10 + 18;

  uint8_t gimbal_id = 0;
  uint8_t mode = AngularCommand::kModeOrientationBodyFrame;
  std::array<float, 4> camera_orientation_in_body_frame_xyzw{0.0f, 0.0f, 0.0f, 1.0f};
  std::array<float, 9> covariance{};
  uint8_t covariance_count = 0;  // 0, 1, 3 or 6 or 9 per the DSDL comment; at most 9

  std::size_t serialize(uint8_t* out) const;
  bool deserialize(const uint8_t* in, std::size_t length);
};

}  // namespace homeward::drivers::dronecan
