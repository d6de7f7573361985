// DroneCAN: the golden vectors of independent implementations, the transport layer's rules, and
// float16.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "hex.hpp"
#include "homeward/drivers/dronecan/float16.hpp"
#include "homeward/drivers/dronecan/messages.hpp"
#include "homeward/drivers/dronecan/transfer.hpp"

namespace homeward {
namespace {

using namespace drivers::dronecan;
using test::to_hex;

std::string frame_hex(const can_frame& f) { return to_hex(f.data, f.can_dlc); }

TEST(DronecanCrc, CheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc16_ccitt(reinterpret_cast<const uint8_t*>(s), 9), 0x29B1);
}

TEST(DronecanGolden, NodeStatus) {
  NodeStatus ns;
  ns.uptime_sec = 1234;
  ns.health = 1;
  ns.vendor_specific_status_code = 0xBEEF;
  uint8_t payload[8];
  const auto frames = encode_transfer(24, NodeStatus::kId, 10, 5, NodeStatus::kSignature, payload,
                                      ns.serialize(payload));
  ASSERT_EQ(frames.count, 1u);
  EXPECT_EQ(frames.frames[0].can_id, 0x1801550Au | CAN_EFF_FLAG);
  EXPECT_EQ(frame_hex(frames.frames[0]), "d204000040efbec5");
}

TEST(DronecanGolden, AngularCommandIsAMultiFrameTransfer) {
  AngularCommand cmd;
  cmd.gimbal_id = 0;
  cmd.mode = 2;
  cmd.quaternion_xyzw = {0.0f, 0.0f, 0.7071f, 0.7071f};
  uint8_t payload[16];
  const std::size_t len = cmd.serialize(payload);
  EXPECT_EQ(transfer_crc(AngularCommand::kSignature, payload, len), 0x14F4);
  const auto frames =
      encode_transfer(16, AngularCommand::kId, 10, 3, AngularCommand::kSignature, payload, len);
  ASSERT_EQ(frames.count, 2u);
  EXPECT_EQ(frames.frames[0].can_id, 0x1004100Au | CAN_EFF_FLAG);
  EXPECT_EQ(frame_hex(frames.frames[0]), "f414000200000083");
  EXPECT_EQ(frame_hex(frames.frames[1]), "00a839a83963");
}

TEST(DronecanGolden, GimbalStatus) {
  GimbalStatus s;
  s.mode = 2;
  s.camera_orientation_in_body_frame_xyzw = {0.0f, 0.0f, 0.0f, 1.0f};
  uint8_t payload[32];
  const auto frames = encode_transfer(24, GimbalStatus::kId, 20, 7, GimbalStatus::kSignature,
                                      payload, s.serialize(payload));
  ASSERT_EQ(frames.count, 2u);
  EXPECT_EQ(frames.frames[0].can_id, 0x18041414u | CAN_EFF_FLAG);
  EXPECT_EQ(frame_hex(frames.frames[0]), "bf7b000200000087");
  EXPECT_EQ(frame_hex(frames.frames[1]), "000000003c67");
}

TransferReceiver receiver() {
  TransferReceiver r;
  r.accept(NodeStatus::kId, NodeStatus::kSignature);
  r.accept(AngularCommand::kId, AngularCommand::kSignature);
  r.accept(GimbalStatus::kId, GimbalStatus::kSignature);
  return r;
}

TEST(DronecanTransfer, ReassemblesAndRoundTripsEveryMessage) {
  GimbalStatus s;
  s.gimbal_id = 3;
  s.camera_orientation_in_body_frame_xyzw = {0.1f, -0.2f, 0.3f, 0.9f};
  s.covariance_count = 9;
  for (int i = 0; i < 9; ++i) {
    s.covariance[static_cast<std::size_t>(i)] = 0.01f * static_cast<float>(i + 1);
  }
  uint8_t payload[32];
  const std::size_t len = s.serialize(payload);
  EXPECT_EQ(len, 28u);
  const auto frames =
      encode_transfer(24, GimbalStatus::kId, 20, 31, GimbalStatus::kSignature, payload, len);
  EXPECT_EQ(frames.count, 5u);
  auto r = receiver();
  Transfer t;
  int completed = 0;
  for (std::size_t i = 0; i < frames.count; ++i) {
    completed += r.on_frame(frames.frames[i], 0, t);
  }
  ASSERT_EQ(completed, 1);
  EXPECT_EQ(t.source_node, 20);
  EXPECT_EQ(t.transfer_id, 31);
  GimbalStatus back;
  ASSERT_TRUE(back.deserialize(t.payload.data(), t.length));
  EXPECT_EQ(back.gimbal_id, 3);
  EXPECT_EQ(back.covariance_count, 9);
  EXPECT_NEAR(back.covariance[8], 0.09f, 1e-4);
  EXPECT_NEAR(back.camera_orientation_in_body_frame_xyzw[3], 0.9f, 1e-3);
}

TEST(DronecanTransfer, BadToggleMissingStartAndBadCrcAreDroppedAndCounted) {
  AngularCommand cmd;
  uint8_t payload[16];
  const std::size_t len = cmd.serialize(payload);
  auto frames =
      encode_transfer(16, AngularCommand::kId, 10, 1, AngularCommand::kSignature, payload, len);
  Transfer t;
  {
    auto r = receiver();  // the second frame alone: no start of transfer
    EXPECT_FALSE(r.on_frame(frames.frames[1], 0, t));
    EXPECT_EQ(r.stats().malformed, 1u);
  }
  {
    auto r = receiver();  // toggle flipped on the second frame
    auto bad = frames.frames[1];
    bad.data[bad.can_dlc - 1] ^= 0x20;
    EXPECT_FALSE(r.on_frame(frames.frames[0], 0, t));
    EXPECT_FALSE(r.on_frame(bad, 0, t));
    EXPECT_EQ(r.stats().malformed, 1u);
  }
  {
    auto r = receiver();  // a payload bit flipped: the transfer CRC catches it
    auto bad = frames.frames[1];
    bad.data[1] ^= 0x01;
    EXPECT_FALSE(r.on_frame(frames.frames[0], 0, t));
    EXPECT_FALSE(r.on_frame(bad, 0, t));
    EXPECT_EQ(r.stats().crc_errors, 1u);
  }
  {
    auto r = receiver();  // interrupted transfer, then a new one completes
    EXPECT_FALSE(r.on_frame(frames.frames[0], 0, t));
    auto next =
        encode_transfer(16, AngularCommand::kId, 10, 2, AngularCommand::kSignature, payload, len);
    EXPECT_FALSE(r.on_frame(next.frames[0], 1000, t));
    EXPECT_TRUE(r.on_frame(next.frames[1], 2000, t));
    EXPECT_EQ(t.transfer_id, 2);
  }
}

TEST(DronecanTransfer, TransferOlderThanTwoSecondsIsAbandoned) {
  AngularCommand cmd;
  uint8_t payload[16];
  const std::size_t len = cmd.serialize(payload);
  auto frames =
      encode_transfer(16, AngularCommand::kId, 10, 1, AngularCommand::kSignature, payload, len);
  auto r = receiver();
  Transfer t;
  EXPECT_FALSE(r.on_frame(frames.frames[0], 0, t));
  EXPECT_FALSE(r.on_frame(frames.frames[1], TransferReceiver::kTransferTimeoutNs + 1, t));
  EXPECT_EQ(r.stats().timeouts, 1u);
}

TEST(DronecanTransfer, StandardFramesServicesAndUnknownTypesAreIgnored) {
  auto r = receiver();
  Transfer t;
  can_frame std_frame{};
  std_frame.can_id = 0x123;
  std_frame.can_dlc = 1;
  std_frame.data[0] = 0xC0;
  EXPECT_FALSE(r.on_frame(std_frame, 0, t));
  can_frame unknown{};
  unknown.can_id = message_id(16, 1234, 5) | CAN_EFF_FLAG;
  unknown.can_dlc = 1;
  unknown.data[0] = 0xC0;
  EXPECT_FALSE(r.on_frame(unknown, 0, t));
  EXPECT_EQ(r.stats().frames_ignored, 2u);
  can_frame empty{};
  empty.can_id = message_id(16, NodeStatus::kId, 5) | CAN_EFF_FLAG;
  empty.can_dlc = 0;
  EXPECT_FALSE(r.on_frame(empty, 0, t));
  EXPECT_EQ(r.stats().malformed, 1u);
}

TEST(Float16, KnownValuesAndRoundTrip) {
  EXPECT_EQ(float_to_half(0.0f), 0x0000);
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(float_to_half(1.0f), 0x3C00);
  EXPECT_EQ(float_to_half(-2.0f), 0xC000);
  EXPECT_EQ(float_to_half(0.7071f), 0x39A8);
  EXPECT_EQ(float_to_half(65504.0f), 0x7BFF);
  EXPECT_EQ(float_to_half(1e6f), 0x7C00);
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::infinity()), 0x7C00);
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::nanf("")))));
  EXPECT_EQ(float_to_half(5.960464477539063e-08f), 0x0001);  // smallest subnormal
  EXPECT_EQ(half_to_float(0x0001), 5.960464477539063e-08f);
  // Every finite half survives half -> float -> half.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7C00) == 0x7C00) {
      continue;
    }
    ASSERT_EQ(float_to_half(half_to_float(static_cast<uint16_t>(h))), h) << std::hex << h;
  }
  // Rounding: relative error at most half an ulp (2^-11) in the normal range.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1000.0f, 1000.0f);
  for (int i = 0; i < 10000; ++i) {
    const float v = u(rng);
    if (std::abs(v) < 1e-3f) {
      continue;
    }
    EXPECT_LE(std::abs(half_to_float(float_to_half(v)) - v), std::abs(v) * (1.0f / 2048.0f));
  }
}

}  // namespace
}  // namespace homeward
