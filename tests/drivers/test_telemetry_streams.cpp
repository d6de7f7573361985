// Asking the autopilot for its telemetry: what goes on the wire, the fallback, the rate check
// and the re-request after a reboot, against a fake autopilot that streams only what it was
// asked for, as ArduPilot does on a companion's port.

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <string>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "link_wire.hpp"

namespace homeward {
namespace {

using namespace drivers;
using namespace drivers::mavlink;

int64_t ms(int64_t v) { return v * kNsPerMs; }

// Streams a message only once asked; answers SET_MESSAGE_INTERVAL with `answer`.
struct AskedAutopilot {
  Encoder encoder{1, 1};
  Parser parser;
  uint8_t answer = kResultAccepted;
  bool heartbeats = true;
  bool gps_fix = true;
  uint32_t boot_ms_offset = 0;
  std::array<int64_t, 256> interval_ns{};  // by message id (the ones used here are < 256)
  std::array<int64_t, 256> next_ns{};
  int64_t next_heartbeat_ns = 0;
  std::vector<CommandLong> interval_commands;
  std::vector<RequestDataStream> stream_requests;

  void take(const uint8_t* data, std::size_t n, std::vector<uint8_t>& reply) {
    parser.push(data, n);
    Frame f;
    while (parser.next(f)) {
      CommandLong cmd;
      RequestDataStream rds;
      if (decode(f, cmd) && cmd.command == kCmdSetMessageInterval) {
        interval_commands.push_back(cmd);
        if (answer == kResultAccepted) {
          interval_ns[static_cast<std::size_t>(cmd.param1)] =
              static_cast<int64_t>(cmd.param2) * 1000;
        }
        CommandAck ack;
        ack.command = kCmdSetMessageInterval;
        ack.result = answer;
        put(ack, reply);
      } else if (decode(f, rds)) {
        stream_requests.push_back(rds);
        const std::vector<uint32_t> ids =
            rds.req_stream_id == 10   ? std::vector<uint32_t>{Attitude::kId}
            : rds.req_stream_id == 6  ? std::vector<uint32_t>{LocalPositionNed::kId}
            : rds.req_stream_id == 2  ? std::vector<uint32_t>{GpsRawInt::kId, SysStatus::kId}
            : rds.req_stream_id == 11 ? std::vector<uint32_t>{VfrHud::kId}
                                      : std::vector<uint32_t>{};
        for (uint32_t id : ids) {
          interval_ns[id] = kNsPerSecond / rds.req_message_rate;
        }
      }
    }
  }
  template <class M>
  void put(const M& m, std::vector<uint8_t>& out) {
    test::append_frame(encoder, m, out);
  }
  void stream(int64_t now_ns, std::vector<uint8_t>& out) {
    if (heartbeats && now_ns >= next_heartbeat_ns) {
      Heartbeat hb;
      hb.type = kMavTypeQuadrotor;
      hb.autopilot = kMavAutopilotArdupilotmega;
      put(hb, out);
      next_heartbeat_ns = now_ns + kNsPerSecond;
    }
    auto due = [&](uint32_t id) {
      if (interval_ns[id] <= 0 || now_ns < next_ns[id]) {
        return false;
      }
      next_ns[id] = now_ns + interval_ns[id];
      return true;
    };
    if (due(Attitude::kId)) {
      Attitude a;
      a.time_boot_ms = static_cast<uint32_t>(now_ns / kNsPerMs) - boot_ms_offset;
      put(a, out);
    }
    if (due(LocalPositionNed::kId) && gps_fix) {
      put(LocalPositionNed{}, out);
    }
    if (due(GpsRawInt::kId)) {
      GpsRawInt g;
      g.fix_type = gps_fix ? kGpsFix3d : kGpsFixNone;
      put(g, out);
    }
    if (due(SysStatus::kId)) {
      put(SysStatus{}, out);
    }
    if (due(VfrHud::kId)) {
      put(VfrHud{}, out);
    }
  }
  void forget_requests() {
    interval_ns.fill(0);
    interval_commands.clear();
  }
};

struct Wire : test::LinkWire<AskedAutopilot> {
  uint8_t missing() const { return link.telemetry(t).telemetry_missing; }
};

uint8_t bit(TelemetryStream s) { return static_cast<uint8_t>(1u << static_cast<int>(s)); }

TEST(TelemetryStreams, AsksForEachMessageAtItsRateOnceTheAutopilotIsHeard) {
  Wire w;
  w.ap.heartbeats = false;
  w.run_until(ms(3000));
  EXPECT_TRUE(w.ap.interval_commands.empty()) << "nobody to ask before the first HEARTBEAT";

  w.ap.heartbeats = true;
  w.run_until(ms(6000));
  ASSERT_EQ(w.ap.interval_commands.size(), kTelemetryStreamCount);
  const AutopilotConfig defaults;
  for (std::size_t i = 0; i < kTelemetryStreamCount; ++i) {
    const auto s = static_cast<TelemetryStream>(i);
    const CommandLong& c = w.ap.interval_commands[i];
    EXPECT_EQ(static_cast<uint32_t>(c.param1), message_id(s)) << to_string(s);
    EXPECT_NEAR(c.param2, 1e6 / defaults.telemetry.rate_hz(s), 1.0) << to_string(s);
    EXPECT_EQ(c.target_system, 1);
  }
  EXPECT_TRUE(w.ap.stream_requests.empty());
  EXPECT_EQ(w.missing(), 0) << "every message came at its rate";
}

TEST(TelemetryStreams, FallsBackToRequestDataStreamWhereTheCommandIsRefused) {
  Wire w;
  w.ap.answer = kResultUnsupported;
  w.run_until(ms(6000));
  ASSERT_EQ(w.ap.interval_commands.size(), kTelemetryStreamCount) << "one try each: refused";
  ASSERT_EQ(w.ap.stream_requests.size(), kTelemetryStreamCount);
  EXPECT_EQ(w.ap.stream_requests[0].req_stream_id, 10);  // EXTRA1: ATTITUDE
  EXPECT_EQ(w.ap.stream_requests[0].req_message_rate, 50);
  EXPECT_EQ(w.ap.stream_requests[0].start_stop, 1);
  EXPECT_EQ(w.ap.stream_requests[2].req_stream_id, 2);  // EXTENDED_STATUS: GPS_RAW_INT
  EXPECT_EQ(w.missing(), 0) << "the stream groups carried every message";
}

TEST(TelemetryStreams, NamesAMessageThatDoesNotComeAndClearsItWhenItDoes) {
  Wire w;
  w.run_until(ms(1000));
  w.ap.interval_ns[Attitude::kId] = -1;  // this autopilot will not send ATTITUDE
  // Keep refusing: drop ATTITUDE's interval whenever it is set.
  for (int i = 0; i < 60; ++i) {
    w.run_until(w.t + ms(100));
    w.ap.interval_ns[Attitude::kId] = 0;
  }
  EXPECT_EQ(w.missing(), bit(TelemetryStream::kAttitude));
  char buf[64];
  EXPECT_STREQ(describe_missing(w.missing(), buf, sizeof(buf)), "ATTITUDE");
  const std::size_t asked = w.ap.interval_commands.size();
  EXPECT_GT(asked, kTelemetryStreamCount) << "the missing message is asked for again";

  w.run_until(w.t + ms(8000));  // now it obeys the next request
  EXPECT_EQ(w.missing(), 0);
}

TEST(TelemetryStreams, LocalPositionIsNotExpectedWithoutAGpsFix) {
  Wire w;
  w.ap.gps_fix = false;
  w.run_until(ms(8000));
  EXPECT_EQ(w.missing(), 0) << "no horizontal estimate, no LOCAL_POSITION_NED: not a fault";
  w.ap.gps_fix = true;
  w.ap.interval_ns[LocalPositionNed::kId] = 0;  // and now, with a fix, it does not come
  w.run_until(ms(8500));
  for (int i = 0; i < 40; ++i) {
    w.run_until(w.t + ms(100));
    w.ap.interval_ns[LocalPositionNed::kId] = 0;
  }
  EXPECT_EQ(w.missing(), bit(TelemetryStream::kLocalPosition));
}

TEST(TelemetryStreams, AsksAgainAfterTheAutopilotReboots) {
  Wire w;
  w.run_until(ms(5000));
  ASSERT_EQ(w.missing(), 0);
  // A reboot seen as a heartbeat gap: the new firmware forgot every request.
  w.ap.heartbeats = false;
  w.ap.forget_requests();
  w.run_until(ms(8000));
  w.ap.heartbeats = true;
  w.run_until(ms(14000));
  EXPECT_EQ(w.ap.interval_commands.size(), kTelemetryStreamCount);
  EXPECT_EQ(w.missing(), 0);

  // A reboot seen only in the boot clock (faster than the link timeout).
  w.ap.forget_requests();
  w.ap.interval_ns[Attitude::kId] = ms(20);
  w.ap.boot_ms_offset = 13000;
  w.run_until(ms(18000));
  EXPECT_EQ(w.ap.interval_commands.size(), kTelemetryStreamCount);
  EXPECT_EQ(w.missing(), 0);
}

TEST(TelemetryStreams, DescribesSeveralMissingMessagesInOrder) {
  char buf[64];
  EXPECT_STREQ(describe_missing(bit(TelemetryStream::kAttitude) | bit(TelemetryStream::kVfrHud),
                                buf, sizeof(buf)),
               "ATTITUDE, VFR_HUD");
  EXPECT_STREQ(describe_missing(0, buf, sizeof(buf)), "");
  char tiny[12];
  EXPECT_STREQ(describe_missing(0x1F, tiny, sizeof(tiny)), "ATTITUDE") << "cut at a name";
}

}  // namespace
}  // namespace homeward
