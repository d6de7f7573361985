#include "homeward/drivers/mavlink/frame.hpp"

#include <time.h>

#include <algorithm>
#include <cstring>

#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/drivers/mavlink/sha256.hpp"

namespace homeward::drivers::mavlink {
namespace {

template <class Tuple, std::size_t... I>
constexpr auto make_table(std::index_sequence<I...>) {
  return std::array<MessageInfo, sizeof...(I)>{
      MessageInfo{std::tuple_element_t<I, Tuple>::kId, std::tuple_element_t<I, Tuple>::kCrcExtra,
                  static_cast<uint8_t>(min_length<std::tuple_element_t<I, Tuple>>()),
                  static_cast<uint8_t>(max_length<std::tuple_element_t<I, Tuple>>())}...};
}

constexpr auto kTable =
    make_table<AllMessages>(std::make_index_sequence<std::tuple_size_v<AllMessages>>{});

// 2015-01-01T00:00:00Z as a Unix time, the epoch of MAVLink signing timestamps.
constexpr int64_t kSigningEpochUnix = 1420070400;
// A stream's first signed frame may be at most a minute older than our clock (spec).
constexpr uint64_t kMaxNewStreamAge = 60ull * 100000ull;

void put_u48(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 6; ++i) {
    p[i] = static_cast<uint8_t>(v >> (8 * i));
  }
}

uint64_t get_u48(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 6; ++i) {
    v |= static_cast<uint64_t>(p[i]) << (8 * i);
  }
  return v;
}

}  // namespace

bool parse_signing_key(const std::string& hex, SecretKey& key) {
  if (hex.size() != 2 * key.size()) {
    return false;
  }
  for (std::size_t i = 0; i < key.size(); ++i) {
    uint8_t byte = 0;
    for (int j = 0; j < 2; ++j) {
      const char c = hex[2 * i + static_cast<std::size_t>(j)];
      uint8_t v = 0;
      if (c >= '0' && c <= '9') {
        v = static_cast<uint8_t>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        v = static_cast<uint8_t>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        v = static_cast<uint8_t>(c - 'A' + 10);
      } else {
        return false;
      }
      byte = static_cast<uint8_t>((byte << 4) | v);
    }
    key[i] = byte;
  }
  return true;
}

const MessageInfo* find_message_info(uint32_t msgid) {
  for (const auto& info : kTable) {
    if (info.id == msgid) {
      return &info;
    }
  }
  return nullptr;
}

uint64_t signing_timestamp_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const int64_t us =
      (static_cast<int64_t>(ts.tv_sec) - kSigningEpochUnix) * 1000000 + ts.tv_nsec / 1000;
  return us > 0 ? static_cast<uint64_t>(us / 10) : 0;
}

std::array<uint8_t, 6> compute_signature(const SecretKey& secret, const uint8_t* frame,
                                         std::size_t length, uint8_t link_id, uint64_t timestamp) {
  Sha256 sha;
  sha.update(secret.data(), secret.size());
  sha.update(frame, length);
  uint8_t tail[7];
  tail[0] = link_id;
  put_u48(tail + 1, timestamp);
  sha.update(tail, sizeof(tail));
  const auto digest = sha.finish();
  std::array<uint8_t, 6> sig{};
  std::copy_n(digest.begin(), 6, sig.begin());
  return sig;
}

void Encoder::enable_signing(const SecretKey& secret, uint8_t link_id) {
  signing_ = true;
  secret_ = secret;
  link_id_ = link_id;
}

std::size_t Encoder::encode_payload(uint32_t msgid, uint8_t crc_extra, const uint8_t* payload,
                                    std::size_t length, uint8_t* out) {
  // Trailing-zero truncation (MAVLink 2): the receiver zero-fills, so they need not travel.
  length = std::min(length, kMaxPayloadLength);
  while (length > 1 && payload[length - 1] == 0) {
    --length;
  }
  out[0] = kMagicV2;
  out[1] = static_cast<uint8_t>(length);
  out[2] = signing_ ? kIncompatSigned : 0;
  out[3] = 0;
  out[4] = seq_++;
  out[5] = sysid_;
  out[6] = compid_;
  out[7] = static_cast<uint8_t>(msgid);
  out[8] = static_cast<uint8_t>(msgid >> 8);
  out[9] = static_cast<uint8_t>(msgid >> 16);
  std::memcpy(out + kHeaderLength, payload, length);
  uint16_t crc = crc_x25(out + 1, kHeaderLength - 1 + length);
  crc = crc_x25_accumulate(crc_extra, crc);
  out[kHeaderLength + length] = static_cast<uint8_t>(crc);
  out[kHeaderLength + length + 1] = static_cast<uint8_t>(crc >> 8);
  std::size_t total = kHeaderLength + length + kChecksumLength;
  if (!signing_) {
    return total;
  }
  uint64_t ts = next_timestamp_ ? *next_timestamp_ : signing_timestamp_now();
  next_timestamp_.reset();
  ts = std::max(ts, last_timestamp_ + 1);  // strictly increasing per link
  last_timestamp_ = ts;
  const auto sig = compute_signature(secret_, out, total, link_id_, ts);
  out[total] = link_id_;
  put_u48(out + total + 1, ts);
  std::memcpy(out + total + 7, sig.data(), sig.size());
  return total + kSignatureLength;
}

void Parser::enable_signing(const SecretKey& secret, bool require_signed) {
  signing_ = true;
  require_signed_ = require_signed;
  secret_ = secret;
}

std::size_t Parser::push(const uint8_t* data, std::size_t n) {
  if (start_ > 0 && (end_ + n > buffer_.size())) {
    std::memmove(buffer_.data(), buffer_.data() + start_, end_ - start_);
    end_ -= start_;
    start_ = 0;
  }
  const std::size_t take = std::min(n, buffer_.size() - end_);
  std::memcpy(buffer_.data() + end_, data, take);
  end_ += take;
  return take;
}

bool Parser::accept_signature(const uint8_t* frame, std::size_t unsigned_length, uint8_t sysid,
                              uint8_t compid) {
  const uint8_t* block = frame + unsigned_length;
  const uint8_t link_id = block[0];
  const uint64_t ts = get_u48(block + 1);
  const auto expected = compute_signature(secret_, frame, unsigned_length, link_id, ts);
  // Constant-time comparison: the time taken must not tell an attacker how many bytes matched.
  uint8_t diff = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    diff |= static_cast<uint8_t>(expected[i] ^ block[7 + i]);
  }
  if (diff != 0) {
    ++stats_.bad_signatures;
    return false;
  }
  Stream* stream = nullptr;
  for (std::size_t i = 0; i < stream_count_; ++i) {
    auto& s = streams_[i];
    if (s.sysid == sysid && s.compid == compid && s.link_id == link_id) {
      stream = &s;
      break;
    }
  }
  if (stream != nullptr) {
    if (ts <= stream->timestamp) {
      ++stats_.replays;
      return false;
    }
  } else {
    const uint64_t local = std::max(now_(), latest_timestamp_);
    if (ts + kMaxNewStreamAge < local) {
      ++stats_.replays;
      return false;
    }
    // A full table recycles the slot of the oldest stream.
    std::size_t slot = stream_count_;
    if (stream_count_ == kMaxStreams) {
      slot = 0;
      for (std::size_t i = 1; i < kMaxStreams; ++i) {
        if (streams_[i].timestamp < streams_[slot].timestamp) {
          slot = i;
        }
      }
    } else {
      ++stream_count_;
    }
    stream = &streams_[slot];
    *stream = Stream{sysid, compid, link_id, 0};
  }
  stream->timestamp = ts;
  latest_timestamp_ = std::max(latest_timestamp_, ts);
  return true;
}

bool Parser::next(Frame& out) {
  for (;;) {
    // Resynchronise on the magic byte.
    while (available() > 0 && buffer_[start_] != kMagicV2) {
      ++stats_.bytes_discarded;
      discard(1);
    }
    if (available() < kHeaderLength) {
      return false;
    }
    const uint8_t* h = buffer_.data() + start_;
    const uint8_t len = h[1];
    const uint8_t incompat = h[2];
    if ((incompat & ~kIncompatSigned) != 0) {
      ++stats_.bad_incompat_flags;
      ++stats_.bytes_discarded;
      discard(1);
      continue;
    }
    const bool is_signed = (incompat & kIncompatSigned) != 0;
    const std::size_t unsigned_length = kHeaderLength + len + kChecksumLength;
    const std::size_t total = unsigned_length + (is_signed ? kSignatureLength : 0);
    if (available() < total) {
      return false;
    }
    const uint32_t msgid = static_cast<uint32_t>(h[7]) | (static_cast<uint32_t>(h[8]) << 8) |
                           (static_cast<uint32_t>(h[9]) << 16);
    const MessageInfo* info = find_message_info(msgid);
    if (info == nullptr) {
      // Without its CRC_EXTRA the frame cannot be checked; skip the magic byte only, so a false
      // start inside garbage never swallows the real frame after it.
      ++stats_.unknown_messages;
      ++stats_.bytes_discarded;
      discard(1);
      continue;
    }
    uint16_t crc = crc_x25(h + 1, kHeaderLength - 1 + len);
    crc = crc_x25_accumulate(info->crc_extra, crc);
    const uint16_t got =
        static_cast<uint16_t>(h[kHeaderLength + len] | (h[kHeaderLength + len + 1] << 8));
    if (crc != got) {
      ++stats_.crc_errors;
      ++stats_.bytes_discarded;
      discard(1);
      continue;
    }
    if (signing_) {
      if (!is_signed && require_signed_) {
        ++stats_.unsigned_rejected;
        discard(total);
        continue;
      }
      if (is_signed && !accept_signature(h, unsigned_length, h[5], h[6])) {
        discard(total);
        continue;
      }
    }
    out.len = len;
    out.incompat_flags = incompat;
    out.compat_flags = h[3];
    out.seq = h[4];
    out.sysid = h[5];
    out.compid = h[6];
    out.msgid = msgid;
    std::memcpy(out.payload.data(), h + kHeaderLength, len);
    std::memset(out.payload.data() + len, 0, out.payload.size() - len);
    out.is_signed = is_signed;
    out.link_id = is_signed ? h[unsigned_length] : 0;
    out.timestamp = is_signed ? get_u48(h + unsigned_length + 1) : 0;
    discard(total);
    ++stats_.frames;
    return true;
  }
}

}  // namespace homeward::drivers::mavlink
