// MAVLink 2 codec: golden vectors from independent implementations, the framing rules of the
// specification (truncation, zero-fill, incompat flags, resynchronisation) and message signing.

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "hex.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward {
namespace {

using namespace drivers::mavlink;
using test::from_hex;
using test::to_hex;

std::vector<Frame> parse_all(Parser& parser, const std::vector<uint8_t>& bytes) {
  std::vector<Frame> frames;
  std::size_t offset = 0;
  while (offset < bytes.size()) {
    offset += parser.push(bytes.data() + offset, bytes.size() - offset);
    Frame f;
    while (parser.next(f)) {
      frames.push_back(f);
    }
  }
  return frames;
}

template <class M>
std::vector<uint8_t> encode(Encoder& enc, const M& m) {
  uint8_t buf[kMaxFrameLength];
  const std::size_t n = enc.encode(m, buf);
  return std::vector<uint8_t>(buf, buf + n);
}

TEST(MavlinkCrc, CheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc_x25(reinterpret_cast<const uint8_t*>(s), 9), 0x6F91);
}

TEST(MavlinkCrc, CrcExtraOfEveryMessageMatchesCommonXml) {
  // Also enforced at compile time; spelled out here as the table of PROTOCOLS.md.
  EXPECT_EQ(compute_crc_extra(Heartbeat::kName, Heartbeat::kFields), 50);
  EXPECT_EQ(compute_crc_extra(SysStatus::kName, SysStatus::kFields), 124);
  EXPECT_EQ(compute_crc_extra(GpsRawInt::kName, GpsRawInt::kFields), 24);
  EXPECT_EQ(compute_crc_extra(Attitude::kName, Attitude::kFields), 39);
  EXPECT_EQ(compute_crc_extra(LocalPositionNed::kName, LocalPositionNed::kFields), 185);
  EXPECT_EQ(compute_crc_extra(CommandLong::kName, CommandLong::kFields), 152);
  EXPECT_EQ(compute_crc_extra(CommandAck::kName, CommandAck::kFields), 143);
  EXPECT_EQ(compute_crc_extra(SetAttitudeTarget::kName, SetAttitudeTarget::kFields), 49);
  EXPECT_EQ(compute_crc_extra(AttitudeTarget::kName, AttitudeTarget::kFields), 22);
  EXPECT_EQ(compute_crc_extra(SetPositionTargetLocalNed::kName, SetPositionTargetLocalNed::kFields),
            143);
  EXPECT_EQ(compute_crc_extra(GimbalDeviceSetAttitude::kName, GimbalDeviceSetAttitude::kFields),
            99);
  EXPECT_EQ(
      compute_crc_extra(GimbalDeviceAttitudeStatus::kName, GimbalDeviceAttitudeStatus::kFields),
      137);
  EXPECT_EQ(compute_crc_extra(MissionCount::kName, MissionCount::kFields), 221);
  EXPECT_EQ(compute_crc_extra(MissionRequestInt::kName, MissionRequestInt::kFields), 196);
  EXPECT_EQ(compute_crc_extra(MissionItemInt::kName, MissionItemInt::kFields), 38);
  EXPECT_EQ(compute_crc_extra(MissionAck::kName, MissionAck::kFields), 153);
  EXPECT_EQ(compute_crc_extra(MissionCurrent::kName, MissionCurrent::kFields), 28);
  EXPECT_EQ(compute_crc_extra(StatusText::kName, StatusText::kFields), 83);
}

TEST(MavlinkLengths, MinAndMaxMatchCommonXml) {
  EXPECT_EQ(min_length<SysStatus>(), 31u);
  EXPECT_EQ(max_length<SysStatus>(), 43u);
  EXPECT_EQ(min_length<GpsRawInt>(), 30u);
  EXPECT_EQ(max_length<GpsRawInt>(), 52u);
  EXPECT_EQ(min_length<SetAttitudeTarget>(), 39u);
  EXPECT_EQ(max_length<SetAttitudeTarget>(), 51u);
  EXPECT_EQ(max_length<GimbalDeviceAttitudeStatus>(), 49u);
  EXPECT_EQ(max_length<SetPositionTargetLocalNed>(), 53u);
  EXPECT_EQ(max_length<StatusText>(), 54u);
}

TEST(MavlinkGolden, HeartbeatVector) {
  Encoder enc(255, 190);
  Heartbeat hb;
  hb.custom_mode = 0;
  hb.type = 18;
  hb.autopilot = 8;
  hb.base_mode = 0;
  hb.system_status = 4;
  hb.mavlink_version = 3;
  const auto bytes = encode(enc, hb);
  EXPECT_EQ(to_hex(bytes.data(), bytes.size()), "fd09000000ffbe000000000000001208000403211a");
}

TEST(MavlinkGolden, SetAttitudeTargetVectorIsTruncated) {
  Encoder enc(255, 190);
  encode(enc, Heartbeat{});  // seq 0 spent, the vector has seq 1
  SetAttitudeTarget sp;
  sp.time_boot_ms = 1000;
  sp.q[0] = 1.0f;
  sp.thrust = 0.5f;
  sp.target_system = 1;
  sp.target_component = 1;
  sp.type_mask = 7;
  const auto bytes = encode(enc, sp);
  EXPECT_EQ(bytes[1], 39) << "the zero thrust_body extension must be truncated";
  EXPECT_EQ(to_hex(bytes.data(), bytes.size()),
            "fd27000001ffbe520000e80300000000803f00000000000000000000000000000000000000000000000"
            "00000003f0101078bb6");
}

TEST(MavlinkGolden, VectorsDecodeBack) {
  Parser parser;
  const auto frames = parse_all(parser, from_hex("fd09000000ffbe000000000000001208000403211a"));
  ASSERT_EQ(frames.size(), 1u);
  Heartbeat hb;
  ASSERT_TRUE(decode(frames[0], hb));
  EXPECT_EQ(hb.type, 18);
  EXPECT_EQ(hb.autopilot, 8);
  EXPECT_EQ(hb.system_status, 4);
  EXPECT_EQ(hb.mavlink_version, 3);
  EXPECT_EQ(frames[0].sysid, 255);
  EXPECT_EQ(frames[0].compid, 190);
}

// Builds a frame by hand, for the cases an encoder would never produce.
std::vector<uint8_t> raw_frame(uint32_t msgid, uint8_t crc_extra,
                               const std::vector<uint8_t>& payload, uint8_t incompat = 0) {
  std::vector<uint8_t> f = {kMagicV2,
                            static_cast<uint8_t>(payload.size()),
                            incompat,
                            0,
                            7,
                            1,
                            1,
                            static_cast<uint8_t>(msgid),
                            static_cast<uint8_t>(msgid >> 8),
                            static_cast<uint8_t>(msgid >> 16)};
  f.reserve(f.size() + payload.size() + 2);
  for (uint8_t b : payload) {
    f.push_back(b);  // not insert(): GCC 12 warns falsely (-Warray-bounds) on that here
  }
  uint16_t crc = crc_x25(f.data() + 1, f.size() - 1);
  crc = crc_x25_accumulate(crc_extra, crc);
  f.push_back(static_cast<uint8_t>(crc));
  f.push_back(static_cast<uint8_t>(crc >> 8));
  return f;
}

TEST(MavlinkFraming, ZeroLengthPayloadIsValidAndReadsAsZeros) {
  Parser parser;
  const auto frames = parse_all(parser, raw_frame(Attitude::kId, Attitude::kCrcExtra, {}));
  ASSERT_EQ(frames.size(), 1u);
  Attitude a;
  a.roll = 1.0f;
  ASSERT_TRUE(decode(frames[0], a));
  EXPECT_EQ(a.roll, 0.0f);
  EXPECT_EQ(a.time_boot_ms, 0u);
}

TEST(MavlinkFraming, UnknownIncompatFlagIsDroppedAndCounted) {
  Parser parser;
  auto bad = raw_frame(Heartbeat::kId, Heartbeat::kCrcExtra, {1, 0, 0, 0, 2, 3, 0, 4, 3}, 0x02);
  const auto good = raw_frame(Heartbeat::kId, Heartbeat::kCrcExtra, {1, 0, 0, 0, 2, 3, 0, 4, 3});
  bad.insert(bad.end(), good.begin(), good.end());
  const auto frames = parse_all(parser, bad);
  EXPECT_EQ(frames.size(), 1u);
  EXPECT_EQ(parser.stats().bad_incompat_flags, 1u);
}

TEST(MavlinkFraming, CorruptedFrameIsCountedAndTheNextOneStillArrives) {
  Encoder enc(1, 1);
  Attitude a;
  a.roll = 0.25f;
  auto bytes = encode(enc, a);
  bytes[12] ^= 0x40;  // a bit flip in the payload
  const auto next = encode(enc, a);
  bytes.insert(bytes.end(), next.begin(), next.end());
  Parser parser;
  const auto frames = parse_all(parser, bytes);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].seq, 1);
  EXPECT_EQ(parser.stats().crc_errors, 1u);
}

TEST(MavlinkFraming, ResynchronisesAfterGarbageFullOfMagicBytes) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  Encoder enc(1, 1);
  std::vector<uint8_t> stream;
  int sent = 0;
  for (int round = 0; round < 200; ++round) {
    const int garbage = byte(rng) % 40;
    for (int i = 0; i < garbage; ++i) {
      stream.push_back(i % 5 == 0 ? kMagicV2 : static_cast<uint8_t>(byte(rng)));
    }
    LocalPositionNed p;
    p.time_boot_ms = static_cast<uint32_t>(round);
    p.x = static_cast<float>(round);
    const auto f = encode(enc, p);
    stream.insert(stream.end(), f.begin(), f.end());
    ++sent;
  }
  // A false header in the garbage may claim up to 255 bytes: the parser then waits for them
  // before the CRC tells it to rescan, so a frame right behind it is delayed, never lost. A live
  // line keeps delivering bytes; this recording ends, so it is followed by idle-line bytes.
  stream.insert(stream.end(), kMaxFrameLength, 0x00);
  Parser parser;
  const auto frames = parse_all(parser, stream);
  int in_order = 0;
  for (const auto& f : frames) {
    LocalPositionNed p;
    if (decode(f, p) && p.time_boot_ms == static_cast<uint32_t>(in_order)) {
      ++in_order;
    }
  }
  EXPECT_EQ(in_order, sent);
  EXPECT_GT(parser.stats().bytes_discarded, 1000u);
}

TEST(MavlinkFraming, ByteByByteEqualsBulk) {
  Encoder enc(1, 1);
  std::vector<uint8_t> stream;
  for (int i = 0; i < 20; ++i) {
    CommandAck ack;
    ack.command = static_cast<uint16_t>(i);
    ack.result = kResultAccepted;
    const auto f = encode(enc, ack);
    stream.insert(stream.end(), f.begin(), f.end());
  }
  Parser bulk;
  Parser single;
  const auto a = parse_all(bulk, stream);
  std::size_t count = 0;
  for (uint8_t b : stream) {
    single.push(&b, 1);
    Frame f;
    while (single.next(f)) {
      ++count;
    }
  }
  EXPECT_EQ(a.size(), 20u);
  EXPECT_EQ(count, 20u);
}

template <class M>
void randomise(M& m, std::mt19937& rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::apply(
      [&](auto&... f) {
        auto fill = [&](auto& field) {
          auto* p = reinterpret_cast<uint8_t*>(&field);
          for (std::size_t i = 0; i < sizeof(field); ++i) {
            p[i] = static_cast<uint8_t>(byte(rng));
          }
          // Keep floats finite so that equality is meaningful.
          using T = std::remove_cvref_t<decltype(field)>;
          if constexpr (std::is_floating_point_v<T>) {
            field = static_cast<T>(byte(rng) - 128) / 8;
          } else if constexpr (std::is_array_v<T> &&
                               std::is_floating_point_v<std::remove_extent_t<T>>) {
            for (auto& e : field) {
              e = static_cast<std::remove_extent_t<T>>(byte(rng) - 128) / 8;
            }
          }
        };
        (fill(f), ...);
      },
      M::tie(m));
}

template <class M>
bool same(const M& a, const M& b) {
  uint8_t pa[max_length<M>()];
  uint8_t pb[max_length<M>()];
  pack(a, pa);
  pack(b, pb);
  return std::memcmp(pa, pb, sizeof(pa)) == 0;
}

template <class M>
void round_trip(std::mt19937& rng) {
  Encoder enc(42, 191);
  Parser parser;
  for (int i = 0; i < 50; ++i) {
    M m;
    randomise(m, rng);
    const auto frames = parse_all(parser, encode(enc, m));
    ASSERT_EQ(frames.size(), 1u) << M::kName;
    M back;
    ASSERT_TRUE(decode(frames[0], back));
    EXPECT_TRUE(same(m, back)) << M::kName;
  }
}

TEST(MavlinkMessages, EveryMessageRoundTrips) {
  std::mt19937 rng(9);
  std::apply([&rng](auto... m) { (round_trip<decltype(m)>(rng), ...); }, AllMessages{});
}

SecretKey test_key() {
  SecretKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i] = static_cast<uint8_t>(i * 11 + 3);
  }
  return k;
}

uint64_t fixed_now() { return 500'000'000ull; }

TEST(MavlinkSigning, SignedFramesAreAcceptedAndOthersRejectedAndCounted) {
  Encoder signer(255, 190);
  signer.enable_signing(test_key(), 3);
  Encoder plain(255, 190);
  Encoder wrong_key(255, 190);
  SecretKey other = test_key();
  other[0] ^= 1;
  wrong_key.enable_signing(other, 3);

  Parser parser;
  parser.enable_signing(test_key(), true);
  CommandLong cmd;
  cmd.command = kCmdDoSetMode;

  signer.set_next_signing_timestamp(fixed_now());
  const auto good = encode(signer, cmd);
  EXPECT_EQ(good.size(), 12u + good[1] + 13u);
  EXPECT_EQ(good[2], kIncompatSigned);
  parser.set_local_timestamp_source(&fixed_now);

  auto frames = parse_all(parser, good);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_TRUE(frames[0].is_signed);
  EXPECT_EQ(frames[0].link_id, 3);
  EXPECT_EQ(frames[0].timestamp, fixed_now());

  EXPECT_TRUE(parse_all(parser, encode(plain, cmd)).empty());
  EXPECT_EQ(parser.stats().unsigned_rejected, 1u);

  wrong_key.set_next_signing_timestamp(fixed_now() + 10);
  EXPECT_TRUE(parse_all(parser, encode(wrong_key, cmd)).empty());
  EXPECT_EQ(parser.stats().bad_signatures, 1u);

  EXPECT_TRUE(parse_all(parser, good).empty()) << "a replayed frame must be rejected";
  EXPECT_EQ(parser.stats().replays, 1u);

  // The next genuine frame still passes.
  EXPECT_EQ(parse_all(parser, encode(signer, cmd)).size(), 1u);
  EXPECT_EQ(parser.stats().frames, 2u);
}

TEST(MavlinkSigning, ANewStreamMoreThanAMinuteOldIsRejected) {
  Encoder signer(1, 1);
  signer.enable_signing(test_key(), 0);
  signer.set_next_signing_timestamp(fixed_now() - 61ull * 100000ull);
  Parser parser;
  parser.enable_signing(test_key(), true);
  parser.set_local_timestamp_source(&fixed_now);
  EXPECT_TRUE(parse_all(parser, encode(signer, Heartbeat{})).empty());
  EXPECT_EQ(parser.stats().replays, 1u);
}

TEST(MavlinkSigning, TamperedSignedPayloadIsRejected) {
  Encoder signer(1, 1);
  signer.enable_signing(test_key(), 0);
  Parser parser;
  parser.enable_signing(test_key(), true);
  Attitude a;
  a.yaw = 1.0f;
  auto bytes = encode(signer, a);
  // Change the payload and fix up the CRC: only the signature can catch it.
  bytes[kHeaderLength + 4] ^= 1;
  const std::size_t len = bytes[1];
  uint16_t crc = crc_x25(bytes.data() + 1, kHeaderLength - 1 + len);
  crc = crc_x25_accumulate(Attitude::kCrcExtra, crc);
  bytes[kHeaderLength + len] = static_cast<uint8_t>(crc);
  bytes[kHeaderLength + len + 1] = static_cast<uint8_t>(crc >> 8);
  EXPECT_TRUE(parse_all(parser, bytes).empty());
  EXPECT_EQ(parser.stats().bad_signatures, 1u);
}

TEST(MavlinkSigning, SignedFramesPassAParserWithoutAKey) {
  Encoder signer(1, 1);
  signer.enable_signing(test_key(), 0);
  Parser parser;
  EXPECT_EQ(parse_all(parser, encode(signer, Heartbeat{})).size(), 1u);
}

}  // namespace
}  // namespace homeward
