#include "homeward/drivers/autopilot/telemetry_streams.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::drivers {

using namespace mavlink;

namespace {

struct StreamSpec {
  const char* name;
  uint32_t msgid;
  uint8_t data_stream;  // MAV_DATA_STREAM: EXTENDED_STATUS 2, POSITION 6, EXTRA1 10, EXTRA2 11
};
constexpr StreamSpec kSpecs[kTelemetryStreamCount] = {
    {"ATTITUDE", Attitude::kId, 10},    {"LOCAL_POSITION_NED", LocalPositionNed::kId, 6},
    {"GPS_RAW_INT", GpsRawInt::kId, 2}, {"SYS_STATUS", SysStatus::kId, 2},
    {"VFR_HUD", VfrHud::kId, 11},
};

}  // namespace

const char* to_string(TelemetryStream s) { return kSpecs[static_cast<std::size_t>(s)].name; }

uint32_t message_id(TelemetryStream s) { return kSpecs[static_cast<std::size_t>(s)].msgid; }

uint8_t data_stream(TelemetryStream s) { return kSpecs[static_cast<std::size_t>(s)].data_stream; }

const char* describe_missing(uint8_t mask, char* buf, std::size_t size) {
  if (size == 0) {
    return buf;
  }
  buf[0] = '\0';
  std::size_t used = 0;
  for (std::size_t i = 0; i < kTelemetryStreamCount; ++i) {
    if ((mask & (1u << i)) == 0) {
      continue;
    }
    const char* sep = used > 0 ? ", " : "";
    if (used + std::strlen(sep) + std::strlen(kSpecs[i].name) >= size) {
      break;  // whole names only
    }
    used += static_cast<std::size_t>(
        std::snprintf(buf + used, size - used, "%s%s", sep, kSpecs[i].name));
  }
  return buf;
}

void TelemetryStreamsConfig::read(const ConfigNode& n) {
  n.read("request", request);
  n.read("attitude_hz", attitude_hz);
  n.read("local_position_hz", local_position_hz);
  n.read("gps_raw_hz", gps_raw_hz);
  n.read("sys_status_hz", sys_status_hz);
  n.read("vfr_hud_hz", vfr_hud_hz);
  n.read("grace_s", grace_s);
  n.read("min_fraction", min_fraction);
  n.read("ack_timeout_s", ack_timeout_s);
  n.read("attempts", attempts);
  n.read("rerequest_s", rerequest_s);
}

void TelemetryStreamsConfig::validate(const ConfigNode& n) const {
  for (double hz : {attitude_hz, local_position_hz, gps_raw_hz, sys_status_hz, vfr_hud_hz}) {
    n.require(hz >= 1.0 && hz <= 400.0, "attitude_hz",
              "every stream rate must be in [1, 400] Hz (REQUEST_DATA_STREAM counts whole Hz)");
  }
  n.require(grace_s > 0.0, "grace_s", "must be > 0");
  n.require(min_fraction > 0.0 && min_fraction <= 1.0, "min_fraction", "must be in (0, 1]");
  n.require(ack_timeout_s > 0.0, "ack_timeout_s", "must be > 0");
  n.require(attempts >= 1, "attempts", "must be at least 1");
  n.require(rerequest_s >= 1.0, "rerequest_s", "must be at least 1 s");
}

double TelemetryStreamsConfig::rate_hz(TelemetryStream s) const {
  switch (s) {
    case TelemetryStream::kAttitude:
      return attitude_hz;
    case TelemetryStream::kLocalPosition:
      return local_position_hz;
    case TelemetryStream::kGpsRaw:
      return gps_raw_hz;
    case TelemetryStream::kSysStatus:
      return sys_status_hz;
    case TelemetryStream::kVfrHud:
      return vfr_hud_hz;
  }
  return 1.0;
}

TelemetryStreams::TelemetryStreams(const TelemetryStreamsConfig& config, uint8_t target_system,
                                   uint8_t target_component)
    : config_(config), target_system_(target_system), target_component_(target_component) {}

void TelemetryStreams::restart(int64_t now_ns) {
  for (auto& s : streams_) {
    s = Stream{};
    if (!config_.request) {
      s.step = Step::kRequested;  // the autopilot's SRn_* parameters stream it, or nothing does
      s.requested_ns = now_ns;
    }
  }
  awaiting_ = -1;
  window_start_ns_ = now_ns;
  ++restarts_;
}

void TelemetryStreams::on_heartbeat(int64_t now_ns, int64_t reboot_gap_ns) {
  if (last_heartbeat_ns_ < 0 || now_ns - last_heartbeat_ns_ > reboot_gap_ns) {
    restart(now_ns);
  }
  last_heartbeat_ns_ = now_ns;
  reboot_gap_ns_ = reboot_gap_ns;
}

void TelemetryStreams::on_frame(const Frame& f, int64_t now_ns) {
  for (std::size_t i = 0; i < kTelemetryStreamCount; ++i) {
    if (f.msgid == kSpecs[i].msgid) {
      ++streams_[i].count;
    }
  }
  Attitude att;
  if (decode(f, att)) {
    // A boot clock that goes back is a reboot: the new firmware forgot every request.
    if (att.time_boot_ms + 1000u < last_boot_ms_ && last_heartbeat_ns_ >= 0) {
      restart(now_ns);
    }
    last_boot_ms_ = att.time_boot_ms;
  }
}

void TelemetryStreams::on_ack(uint8_t result, int64_t now_ns) {
  if (awaiting_ < 0) {
    return;
  }
  Stream& s = streams_[static_cast<std::size_t>(awaiting_)];
  if (result == kResultAccepted) {
    s.step = Step::kRequested;
    s.requested_ns = now_ns;
  } else if (result != 5) {    // IN_PROGRESS is not final
    s.step = Step::kFallback;  // DENIED, UNSUPPORTED, FAILED: ask by stream group
  }
  if (result != 5) {
    awaiting_ = -1;
  }
}

bool TelemetryStreams::expected(std::size_t i) const {
  return static_cast<TelemetryStream>(i) != TelemetryStream::kLocalPosition || gps_ok_;
}

void TelemetryStreams::judge_window(int64_t now_ns) {
  const double window_s = ns_to_seconds(now_ns - window_start_ns_);
  const int64_t grace = seconds_to_ns(config_.grace_s);
  for (std::size_t i = 0; i < kTelemetryStreamCount; ++i) {
    Stream& s = streams_[i];
    s.measured_hz = s.count / window_s;
    s.count = 0;
    const uint8_t bit = static_cast<uint8_t>(1u << i);
    const bool judged = s.requested_ns >= 0 && now_ns - s.requested_ns >= grace;
    const double wanted = config_.rate_hz(static_cast<TelemetryStream>(i));
    if (!expected(i) || (judged && s.measured_hz >= config_.min_fraction * wanted)) {
      missing_ &= static_cast<uint8_t>(~bit);
    } else if (judged) {
      missing_ |= bit;
      if (s.step == Step::kRequested &&
          now_ns - s.requested_ns >= seconds_to_ns(config_.rerequest_s)) {
        s.step = Step::kToRequest;  // ask again; the flag stays until the rate comes
        s.attempts = 0;
      }
    }
  }
  window_start_ns_ = now_ns;
}

std::size_t TelemetryStreams::send_next(int64_t now_ns, Encoder& encoder, uint8_t* out) {
  if (awaiting_ >= 0) {
    Stream& s = streams_[static_cast<std::size_t>(awaiting_)];
    if (now_ns - s.sent_ns < seconds_to_ns(config_.ack_timeout_s)) {
      return 0;  // one SET_MESSAGE_INTERVAL at a time: COMMAND_ACK does not say which
    }
    s.step = s.attempts >= config_.attempts ? Step::kFallback : Step::kToRequest;
    awaiting_ = -1;
  }
  for (std::size_t i = 0; i < kTelemetryStreamCount; ++i) {
    Stream& s = streams_[i];
    double hz = config_.rate_hz(static_cast<TelemetryStream>(i));
    if (s.step == Step::kToRequest) {
      CommandLong cmd;
      cmd.command = kCmdSetMessageInterval;
      cmd.target_system = target_system_;
      cmd.target_component = target_component_;
      cmd.confirmation = static_cast<uint8_t>(s.attempts);
      cmd.param1 = static_cast<float>(kSpecs[i].msgid);
      cmd.param2 = static_cast<float>(1e6 / hz);  // interval, microseconds
      ++s.attempts;
      s.sent_ns = now_ns;
      s.step = Step::kAwaitingAck;
      awaiting_ = static_cast<int>(i);
      return encoder.encode(cmd, out);
    }
    if (s.step == Step::kFallback) {
      // A stream group has one rate: the fastest its messages need.
      for (std::size_t j = 0; j < kTelemetryStreamCount; ++j) {
        if (kSpecs[j].data_stream == kSpecs[i].data_stream) {
          hz = std::max(hz, config_.rate_hz(static_cast<TelemetryStream>(j)));
        }
      }
      RequestDataStream r;
      r.target_system = target_system_;
      r.target_component = target_component_;
      r.req_stream_id = kSpecs[i].data_stream;
      r.req_message_rate = static_cast<uint16_t>(hz + 0.5);
      r.start_stop = 1;
      s.step = Step::kRequested;
      s.requested_ns = now_ns;
      return encoder.encode(r, out);
    }
  }
  return 0;
}

std::size_t TelemetryStreams::produce(int64_t now_ns, Encoder& encoder, uint8_t* out) {
  if (last_heartbeat_ns_ < 0 || now_ns - last_heartbeat_ns_ > reboot_gap_ns_) {
    return 0;  // nobody to ask yet, or the link is down: its loss is flagged, not the rates
  }
  if (now_ns - window_start_ns_ >= kNsPerSecond) {
    judge_window(now_ns);
  }
  return config_.request ? send_next(now_ns, encoder, out) : 0;
}

}  // namespace homeward::drivers
