#include "homeward/control_rt/ground_link.hpp"

#include "homeward/drivers/autopilot/telemetry_streams.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/safety_monitor.hpp"
#include "homeward/drivers/autopilot/telemetry_streams.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/ground_protocol.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::control {

namespace ground = drivers::mavlink::ground;

namespace mav = drivers::mavlink;

void GroundLinkConfig::read(const ConfigNode& n) {
  n.read("bind", bind);
  n.read("ground", ground);
  n.read("key_file", key_file);
  n.read("status_rate_hz", status_rate_hz);
  n.read("heartbeat_rate_hz", heartbeat_rate_hz);
  n.read("ack_timeout_s", ack_timeout_s);
  n.read_byte("system_id", system_id, 1, 255);
  n.read_byte("component_id", component_id, 1, 255);
}

void GroundLinkConfig::validate(const ConfigNode& n) const {
  n.require(ack_timeout_s > 0.0 && ack_timeout_s <= 10.0, "ack_timeout_s", "must be in (0, 10] s");
  n.require(status_rate_hz > 0.0 && status_rate_hz <= 10.0, "status_rate_hz",
            "must be in (0, 10] (a telemetry radio carries about 2 kB/s)");
  n.require(heartbeat_rate_hz > 0.0 && heartbeat_rate_hz <= 5.0, "heartbeat_rate_hz",
            "must be in (0, 5]");
}

GroundLink::GroundLink(const GroundLinkConfig& config, const mav::SecretKey& key)
    : config_(config),
      encoder_(config.system_id, config.component_id),
      mission_(config.system_id, config.component_id) {
  parser_.enable_signing(key, true);
  encoder_.enable_signing(key, ground::kCompanionLinkId);
}

const GroundLinkStats& GroundLink::stats() const {
  const auto& p = parser_.stats();
  stats_.unsigned_rejected = p.unsigned_rejected;
  stats_.bad_signatures = p.bad_signatures;
  stats_.replays = p.replays;
  stats_.rejected = p.unsigned_rejected + p.bad_signatures + p.replays;
  return stats_;
}

void GroundLink::on_bytes(const uint8_t* data, std::size_t n, int64_t now_ns) {
  mav::Frame f;
  for (std::size_t off = 0; off < n;) {
    off += parser_.push(data + off, n - off);
    while (parser_.next(f)) {
      handle(f, now_ns);
    }
  }
}

void GroundLink::queue_ack(uint16_t command, uint8_t result, uint8_t sysid, uint8_t compid) {
  mav::CommandAck ack;
  ack.command = command;
  ack.result = result;
  ack.target_system = sysid;
  ack.target_component = compid;
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t len = encoder_.encode(ack, buf);
  pending_.insert(pending_.end(), buf, buf + len);
}

void GroundLink::text(uint8_t severity, const std::string& s, uint16_t id, uint8_t chunk_seq) {
  mav::StatusText t;
  t.severity = severity;
  t.id = id;
  t.chunk_seq = chunk_seq;
  // STATUSTEXT carries up to 50 characters, NUL-terminated only when shorter.
  std::memcpy(t.text, s.data(), std::min(s.size(), sizeof(t.text)));
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t len = encoder_.encode(t, buf);
  pending_.insert(pending_.end(), buf, buf + len);
}

// MAVLink's long STATUSTEXT (common.xml, STATUSTEXT's id and chunk_seq): chunks of 50
// characters under one non-zero id, numbered from 0; the chunk with a NUL in its text is the
// last (one of 50 characters then needs an empty chunk after it). A station that reassembles
// (QGroundControl, MAVProxy, gcs::GroundStation) shows one line; one that does not, the pieces.
void GroundLink::text_lines(uint8_t severity, const std::string& s) {
  constexpr std::size_t kWidth = sizeof(mav::StatusText{}.text);
  if (s.size() < kWidth) {
    text(severity, s);
    return;
  }
  next_text_id_ = static_cast<uint16_t>(next_text_id_ == 0xFFFF ? 1 : next_text_id_ + 1);
  for (std::size_t begin = 0, seq = 0; begin <= s.size(); begin += kWidth, ++seq) {
    text(severity, s.substr(begin, kWidth), next_text_id_, static_cast<uint8_t>(seq));
  }
}

// Once per reading (link-up, each reboot of the autopilot): the values read, those that never
// came, and the refusal an unfit one brings, so that the operator sees why start-mission is
// refused before asking for it.
void GroundLink::report_parameters(const GroundStatus& st) {
  if (st.firmware.verdict == FirmwareVerdict::kPending || st.parameters.count == 0 ||
      st.parameters.generation == reported_parameters_) {
    return;
  }
  reported_parameters_ = st.parameters.generation;
  char values[256];
  describe_parameters(st.parameters, values, sizeof(values));
  text_lines(mav::kSeverityInfo, std::string(ground::kFirmwareValuesText) + values);
  if (st.firmware.missing[0] != '\0') {
    text_lines(mav::kSeverityWarning,
               std::string("not read (configured values used): ") + st.firmware.missing);
  }
  if (st.firmware.verdict == FirmwareVerdict::kUnfit) {
    text_lines(mav::kSeverityCritical,
               std::string(ground::kFirmwareRefusedText) + st.firmware.problem);
  }
}

void GroundLink::handle(const mav::Frame& f, int64_t now_ns) {
  if (f.sysid == config_.system_id) {
    // The companion's own frames played back (a looped radio, a reflecting router): validly
    // signed, but not the operator, and never proof that the operator is there.
    ++stats_.own_frames_ignored;
    return;
  }
  stats_.last_heard_ns = now_ns;
  ++accepted_window_;
  mav::Heartbeat hb;
  mav::CommandLong cmd;
  if (mav::decode(f, hb)) {
    return;  // the operator is there: last_heard_ns is the ground watchdog's input
  }
  if (f.msgid == mav::MissionCount::kId || f.msgid == mav::MissionItemInt::kId) {
    drivers::mission::append_frames(encoder_, pending_, [&](drivers::mission::Outbox& box) {
      mission_.on_frame(f, now_ns, box);
    });
    report_ground_mission();
    return;
  }
  if (!mav::decode(f, cmd) || (cmd.target_system != config_.system_id && cmd.target_system != 0) ||
      (cmd.target_component != config_.component_id && cmd.target_component != 0)) {
    return;
  }
  ipc::CommandType type = ipc::CommandType::kNone;
  switch (cmd.command) {
    case ground::kCmdReturnToLaunch:
      type = ipc::CommandType::kReturn;
      break;
    case ground::kCmdPauseContinue:
      type = cmd.param1 < 0.5f ? ipc::CommandType::kHold : ipc::CommandType::kResume;
      break;
    case ground::kCmdGuidedEnable:
      type =
          cmd.param1 > 0.5f ? ipc::CommandType::kTakeAuthority : ipc::CommandType::kReleaseToPilot;
      break;
    case ground::kCmdMissionStart:
      type = ipc::CommandType::kStartMission;
      break;
    case ground::kCmdUser1:
      type = std::abs(cmd.param1 - ground::kUser1Learn) < 0.01f ? ipc::CommandType::kLearn
                                                                : ipc::CommandType::kNone;
      break;
    default:
      break;
  }
  if (type == ipc::CommandType::kNone) {
    ++stats_.commands_unsupported;
    queue_ack(cmd.command, mav::kResultUnsupported, f.sysid, f.compid);
    return;
  }
  ipc::OperatorCommand c;
  c.type = type;
  c.t_ns = now_ns;
  c.source = 0;  // the ground station
  c.sequence = next_sequence_++;
  commands_.push_back(c);
  awaiting_.push_back(AwaitingVerdict{c.sequence, cmd.command, f.sysid, f.compid, now_ns});
  ++stats_.commands_accepted;
}

void GroundLink::set_status(const GroundStatus& status) {
  status_ = status;
  report_parameters(status);
  const auto& st = status.control;
  const bool autopilot_lost = (st.safety_flags & kFlagAutopilotLost) != 0;
  if (autopilot_lost != reported_autopilot_lost_) {
    // A link that never came up is named as such (learn and return wait for it). STATUSTEXT
    // holds 50 characters.
    text(autopilot_lost ? mav::kSeverityWarning : mav::kSeverityInfo,
         autopilot_lost ? "autopilot not heard: check the serial link" : "autopilot heard");
    reported_autopilot_lost_ = autopilot_lost;
  }
  if (st.telemetry_missing != reported_missing_) {
    // One line when the set of missing autopilot messages changes, naming them.
    char names[64];
    char line[80];
    if (st.telemetry_missing != 0) {
      std::snprintf(line, sizeof(line), "telemetry missing: %s",
                    drivers::describe_missing(st.telemetry_missing, names, sizeof(names)));
    } else {
      std::snprintf(line, sizeof(line), "telemetry restored");
    }
    text(st.telemetry_missing != 0 ? mav::kSeverityWarning : mav::kSeverityInfo, line);
    reported_missing_ = st.telemetry_missing;
  }
  if (st.map_storage_failed != 0 && !reported_storage_failed_) {
    // Once: the map no longer reaches the disk; how much of it would survive a power cut
    // (within STATUSTEXT's 50 characters for routes of up to a million vertices).
    char line[64];
    std::snprintf(line, sizeof(line), "map storage failed: %u/%u vertices on disk",
                  st.map_vertices_durable, st.map_vertices);
    text(mav::kSeverityWarning, line);
    reported_storage_failed_ = true;
  }
  const uint32_t held = std::min(st.verdict_count, ipc::ControlStatus::kVerdicts);
  for (uint32_t k = st.verdict_count - held; k < st.verdict_count; ++k) {
    const auto& v = st.verdicts[k % ipc::ControlStatus::kVerdicts];
    if (v.source != 0) {
      continue;
    }
    for (auto it = awaiting_.begin(); it != awaiting_.end(); ++it) {
      if (it->sequence == v.sequence) {
        queue_ack(it->command, v.result, it->sysid, it->compid);
        awaiting_.erase(it);
        break;
      }
    }
  }
}

void GroundLink::report_ground_mission() {
  if (const auto result = mission_.take_result()) {
    if (*result == drivers::mission::kResultAccepted) {
      ++stats_.missions_received;
    } else {
      text(mav::kSeverityWarning,
           std::string("mission from the ground: ") + drivers::mission::result_name(*result));
    }
  }
}

bool GroundLink::take_mission(drivers::mission::Mission& out) {
  if (!mission_.take_mission(out)) {
    return false;
  }
  char line[64];
  std::snprintf(line, sizeof(line), "mission: %u items received, to the autopilot",
                static_cast<unsigned>(out.count));
  text(mav::kSeverityInfo, line);
  return true;
}

void GroundLink::on_mission_result(uint8_t result, uint16_t items) {
  char line[64];
  if (result == drivers::mission::kResultAccepted) {
    std::snprintf(line, sizeof(line), "%s %u items", ground::kMissionAcceptedText,
                  static_cast<unsigned>(items));
  } else {
    std::snprintf(line, sizeof(line), "%s %s", ground::kMissionRefusedText,
                  drivers::mission::result_name(result));
  }
  text(result == drivers::mission::kResultAccepted ? mav::kSeverityInfo : mav::kSeverityWarning,
       line);
}

bool GroundLink::take_command(ipc::OperatorCommand& out) {
  if (commands_.empty()) {
    return false;
  }
  out = commands_.front();
  commands_.pop_front();
  return true;
}

void GroundLink::on_transition(const Transition& t, int64_t) {
  char line[64];
  std::snprintf(line, sizeof(line), "%s>%s: %s", to_string(t.from), to_string(t.to),
                to_string(t.cause));
  const bool alarm = t.to == State::kHold || t.to == State::kManual;
  text(alarm ? mav::kSeverityWarning : mav::kSeverityInfo, line);
}

void GroundLink::produce(int64_t now_ns, std::vector<uint8_t>& out) {
  if (boot_ns_ < 0) {
    boot_ns_ = now_ns;
    window_start_ns_ = now_ns;
  }
  if (now_ns - window_start_ns_ >= kNsPerSecond) {
    accepted_last_second_ = accepted_window_;
    accepted_window_ = 0;
    window_start_ns_ = now_ns;
  }
  const std::size_t before = out.size();
  // A command control never judged (the loop is not running, or the status did not come back).
  while (!awaiting_.empty() &&
         now_ns - awaiting_.front().t_ns > seconds_to_ns(config_.ack_timeout_s)) {
    const AwaitingVerdict& a = awaiting_.front();
    queue_ack(a.command, mav::kResultFailed, a.sysid, a.compid);
    ++stats_.commands_unanswered;
    awaiting_.pop_front();
  }
  if (mission_.active()) {
    drivers::mission::append_frames(
        encoder_, pending_, [&](drivers::mission::Outbox& box) { mission_.poll(now_ns, box); });
    report_ground_mission();
  }
  out.insert(out.end(), pending_.begin(), pending_.end());
  pending_.clear();
  uint8_t buf[mav::kMaxFrameLength];
  if (stats().rejected > reported_rejected_) {
    char line[64];
    std::snprintf(line, sizeof(line), "ground link: %llu frames rejected (signing)",
                  static_cast<unsigned long long>(stats_.rejected));
    text(mav::kSeverityWarning, line);
    reported_rejected_ = stats_.rejected;
    out.insert(out.end(), pending_.begin(), pending_.end());
    pending_.clear();
  }
  if (now_ns >= next_heartbeat_ns_) {
    mav::Heartbeat hb;
    hb.type = mav::kMavTypeOnboardController;
    hb.autopilot = mav::kMavAutopilotInvalid;
    hb.custom_mode = static_cast<uint32_t>(status_.control.state);
    const bool alarm = status_.control.state == ipc::ControlState::kHold ||
                       status_.control.state == ipc::ControlState::kManual;
    hb.system_status = alarm ? ground::kMavStateCritical : ground::kMavStateActive;
    const std::size_t len = encoder_.encode(hb, buf);
    out.insert(out.end(), buf, buf + len);
    next_heartbeat_ns_ = now_ns + static_cast<int64_t>(1e9 / config_.heartbeat_rate_hz);
  }
  if (now_ns >= next_status_ns_) {
    const uint32_t boot_ms = static_cast<uint32_t>((now_ns - boot_ns_) / kNsPerMs);
    auto value = [&](const char* name, double v) {
      mav::NamedValueFloat m;
      m.time_boot_ms = boot_ms;
      std::memcpy(m.name, name, std::min(std::strlen(name), sizeof(m.name)));
      m.value = static_cast<float>(v);
      const std::size_t len = encoder_.encode(m, buf);
      out.insert(out.end(), buf, buf + len);
    };
    const auto& c = status_.control;
    value(ground::kPhase, static_cast<double>(status_.phase));
    value(ground::kLocalized, status_.localized ? 1.0 : 0.0);
    value(ground::kInliers, status_.inliers);
    value(ground::kCrossTrack, c.cross_track_m);
    value(ground::kHomeDist, c.distance_to_home_m);
    value(ground::kFlags, c.safety_flags);
    value(ground::kSnapAge, c.snapshot_age_ms);
    value(ground::kRejected, static_cast<double>(stats_.rejected));
    value(ground::kLinkRx, static_cast<double>(accepted_last_second_));
    next_status_ns_ = now_ns + static_cast<int64_t>(1e9 / config_.status_rate_hz);
  }
  stats_.bytes_out += out.size() - before;
}

}  // namespace homeward::control
