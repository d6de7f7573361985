#pragma once
// DroneCAN (UAVCAN v0) message transfers over CAN 2.0B (the DroneCAN specification, "CAN bus
// transport layer"):
// - 29-bit identifier: priority (bits 28-24), data type id (23-8), service bit 7 = 0, source
//   node id (6-0); always an extended frame;
// - the last data byte of every frame is the tail byte: start (bit 7), end (6), toggle (5),
//   transfer id (4-0);
// - a payload over 7 bytes is a multi-frame transfer whose first two bytes are the transfer CRC
//   (CRC-16-CCITT-FALSE seeded by the data type signature, little-endian), all frames but the
//   last full, toggle starting at 0 and alternating.
// The receiver reassembles per (data type, source node), checks toggle, transfer id and CRC,
// and drops, and counts, anything else.

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>

namespace homeward::drivers::dronecan {

constexpr std::size_t kMaxTransferPayload = 256;
constexpr std::size_t kMaxFramesPerTransfer = (kMaxTransferPayload + 2 + 6) / 7;

/// CRC-16-CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection; check value 0x29B1.
uint16_t crc16_ccitt(const uint8_t* data, std::size_t n, uint16_t crc = 0xFFFF);
/// The transfer CRC: the CRC of the data type signature (8 bytes, little-endian), then payload.
uint16_t transfer_crc(uint64_t data_type_signature, const uint8_t* payload, std::size_t n);

constexpr uint32_t message_id(uint8_t priority, uint16_t data_type_id, uint8_t source_node) {
  return (static_cast<uint32_t>(priority & 0x1F) << 24) |
         (static_cast<uint32_t>(data_type_id) << 8) | (source_node & 0x7F);
}

struct TransferFrames {
  std::array<can_frame, kMaxFramesPerTransfer> frames{};
  std::size_t count = 0;
};

/// Splits a message transfer into CAN frames.
TransferFrames encode_transfer(uint8_t priority, uint16_t data_type_id, uint8_t source_node,
                               uint8_t transfer_id, uint64_t data_type_signature,
                               const uint8_t* payload, std::size_t length);

struct Transfer {
  uint16_t data_type_id = 0;
  uint8_t source_node = 0;
  uint8_t priority = 0;
  uint8_t transfer_id = 0;
  int64_t t_ns = 0;  // reception of the first frame
  std::size_t length = 0;
  std::array<uint8_t, kMaxTransferPayload> payload{};
};

struct ReceiverStats {
  uint64_t transfers = 0;
  uint64_t frames_ignored = 0;  // standard ids, RTR/error frames, services, unknown types
  uint64_t malformed = 0;       // empty frames, bad toggle, missing start, overlong
  uint64_t crc_errors = 0;
  uint64_t timeouts = 0;  // transfers abandoned half way
};

class TransferReceiver {
 public:
  /// The data types to accept, with their signatures (needed for multi-frame CRCs).
  struct Type {
    uint16_t id;
    uint64_t signature;
  };
  static constexpr std::size_t kMaxTypes = 8;
  static constexpr std::size_t kMaxSessions = 16;
  /// A transfer must complete within this time of its first frame (spec: 2 s).
  static constexpr int64_t kTransferTimeoutNs = 2'000'000'000;

  void accept(uint16_t data_type_id, uint64_t signature);

  /// Feeds one frame; returns true and fills out when it completes a transfer.
  bool on_frame(const can_frame& frame, int64_t now_ns, Transfer& out);

  const ReceiverStats& stats() const { return stats_; }

 private:
  struct Session {
    bool active = false;
    uint16_t data_type_id = 0;
    uint8_t source_node = 0;
    uint8_t transfer_id = 0;
    bool expected_toggle = false;
    int64_t started_ns = 0;
    std::size_t length = 0;
    std::array<uint8_t, kMaxTransferPayload + 2> buffer{};
  };
  const Type* find_type(uint16_t id) const;
  Session* session_for(uint16_t type, uint8_t node, int64_t now_ns);

  std::array<Type, kMaxTypes> types_{};
  std::size_t type_count_ = 0;
  std::array<Session, kMaxSessions> sessions_{};
  ReceiverStats stats_;
};

}  // namespace homeward::drivers::dronecan
