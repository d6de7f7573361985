#pragma once
// MAVLink 2 framing: encoder (with trailing-zero truncation and message signing) and a stream
// parser that resynchronises after garbage, verifies the CRC with each message's CRC_EXTRA,
// rejects unknown incompat flags, and, when signing is on, rejects unsigned, badly signed and
// replayed frames. Both are allocation-free and never read outside their buffers.
//
// Wire format (MAVLink developer guide, "Packet Serialization" and "Message Signing"):
//   0xFD len incompat compat seq sysid compid msgid[3] payload[len] crc[2] (signature[13])
//   signature = link_id, timestamp (48-bit LE, 10 us since 2015-01-01 UTC),
//               first 6 bytes of SHA-256(secret[32] + header + payload + crc + link_id + ts)

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "homeward/drivers/mavlink/message_codec.hpp"

namespace homeward::drivers::mavlink {

constexpr uint8_t kMagicV2 = 0xFD;
constexpr std::size_t kHeaderLength = 10;
constexpr std::size_t kChecksumLength = 2;
constexpr std::size_t kSignatureLength = 13;
constexpr std::size_t kMaxPayloadLength = 255;
constexpr std::size_t kMaxFrameLength =
    kHeaderLength + kMaxPayloadLength + kChecksumLength + kSignatureLength;
constexpr uint8_t kIncompatSigned = 0x01;

using SecretKey = std::array<uint8_t, 32>;

/// Parses a 64-hex-digit signing key. False if it is not exactly that.
bool parse_signing_key(const std::string& hex, SecretKey& key);

/// One received frame; payload is zero-filled past len, so decoders never see stale bytes.
struct Frame {
  uint8_t len = 0;
  uint8_t incompat_flags = 0;
  uint8_t compat_flags = 0;
  uint8_t seq = 0;
  uint8_t sysid = 0;
  uint8_t compid = 0;
  uint32_t msgid = 0;
  std::array<uint8_t, kMaxPayloadLength> payload{};
  bool is_signed = false;
  uint8_t link_id = 0;
  uint64_t timestamp = 0;
};

/// Decodes a frame into message M. Returns false if the frame carries another message.
template <class M>
bool decode(const Frame& frame, M& out) {
  if (frame.msgid != M::kId) {
    return false;
  }
  unpack(frame.payload.data(), frame.len, out);
  return true;
}

/// CRC_EXTRA and lengths of the messages this codec knows (messages.hpp).
struct MessageInfo {
  uint32_t id;
  uint8_t crc_extra;
  uint8_t min_length;
  uint8_t max_length;
};
const MessageInfo* find_message_info(uint32_t msgid);

/// The signing timestamp now: 10 us units since 2015-01-01 00:00 UTC, from CLOCK_REALTIME.
uint64_t signing_timestamp_now();

/// First 6 bytes of SHA-256(secret + header + payload + crc + link_id + timestamp), where
/// frame_without_signature is the frame from the magic byte to the CRC.
std::array<uint8_t, 6> compute_signature(const SecretKey& secret,
                                         const uint8_t* frame_without_signature, std::size_t length,
                                         uint8_t link_id, uint64_t timestamp);

class Encoder {
 public:
  Encoder(uint8_t sysid, uint8_t compid) : sysid_(sysid), compid_(compid) {}

  /// Signs every frame from now on. Timestamps come from signing_timestamp_now(), kept
  /// strictly increasing as the specification requires.
  void enable_signing(const SecretKey& secret, uint8_t link_id);
  /// For tests and golden vectors: the next signature uses exactly this timestamp.
  void set_next_signing_timestamp(uint64_t timestamp) { next_timestamp_ = timestamp; }
  /// Signatures from now on carry timestamps above `floor`: a timestamp restored from storage,
  /// so that a system without a real-time clock never goes back across restarts.
  void set_signing_timestamp_floor(uint64_t floor) {
    last_timestamp_ = floor > last_timestamp_ ? floor : last_timestamp_;
  }
  uint64_t last_signing_timestamp() const { return last_timestamp_; }

  /// Frames message m into out (kMaxFrameLength bytes). Returns the frame's length.
  template <class M>
  std::size_t encode(const M& m, uint8_t* out) {
    uint8_t payload[max_length<M>()];
    pack(m, payload);
    return encode_payload(M::kId, M::kCrcExtra, payload, max_length<M>(), out);
  }

  /// Frames a serialised payload; trailing zero bytes are stripped (keeping at least one).
  std::size_t encode_payload(uint32_t msgid, uint8_t crc_extra, const uint8_t* payload,
                             std::size_t length, uint8_t* out);

  uint8_t sysid() const { return sysid_; }
  uint8_t compid() const { return compid_; }

 private:
  uint8_t sysid_;
  uint8_t compid_;
  uint8_t seq_ = 0;
  bool signing_ = false;
  SecretKey secret_{};
  uint8_t link_id_ = 0;
  uint64_t last_timestamp_ = 0;
  std::optional<uint64_t> next_timestamp_;
};

struct ParserStats {
  uint64_t frames = 0;           // accepted
  uint64_t bytes_discarded = 0;  // garbage skipped while resynchronising
  uint64_t crc_errors = 0;
  uint64_t bad_incompat_flags = 0;  // frames with incompat bits we do not implement
  uint64_t unknown_messages = 0;    // valid framing, but a msgid this codec does not know
  uint64_t unsigned_rejected = 0;   // signing required, frame unsigned
  uint64_t bad_signatures = 0;
  uint64_t replays = 0;  // timestamp not newer than the stream's last one
  uint64_t dropped_total() const {
    return crc_errors + bad_incompat_flags + unknown_messages + unsigned_rejected + bad_signatures +
           replays;
  }
};

class Parser {
 public:
  /// Verifies signatures with secret; with require_signed, unsigned frames are rejected.
  void enable_signing(const SecretKey& secret, bool require_signed);
  /// For tests: the local clock that bounds how old a new stream's first timestamp may be.
  void set_local_timestamp_source(uint64_t (*now)()) { now_ = now; }

  /// Appends received bytes. Returns how many were taken (fewer than n only when the internal
  /// buffer is full: call next() until it returns false, then push the rest).
  std::size_t push(const uint8_t* data, std::size_t n);
  /// Extracts the next valid frame. Returns false when no complete frame is buffered.
  bool next(Frame& out);

  const ParserStats& stats() const { return stats_; }

 private:
  struct Stream {
    uint8_t sysid;
    uint8_t compid;
    uint8_t link_id;
    uint64_t timestamp;
  };
  static constexpr std::size_t kBufferSize = 4 * kMaxFrameLength;
  static constexpr std::size_t kMaxStreams = 32;

  void discard(std::size_t n) { start_ += n; }
  std::size_t available() const { return end_ - start_; }
  bool accept_signature(const uint8_t* frame, std::size_t unsigned_length, uint8_t sysid,
                        uint8_t compid);

  std::array<uint8_t, kBufferSize> buffer_{};
  std::size_t start_ = 0;
  std::size_t end_ = 0;
  ParserStats stats_;
  bool signing_ = false;
  bool require_signed_ = false;
  SecretKey secret_{};
  std::array<Stream, kMaxStreams> streams_{};
  std::size_t stream_count_ = 0;
  uint64_t latest_timestamp_ = 0;
  uint64_t (*now_)() = &signing_timestamp_now;
};

}  // namespace homeward::drivers::mavlink
