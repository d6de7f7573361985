#include "homeward/gcs/ground_station.hpp"

#include <cstring>

#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/ground_protocol.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::gcs {

namespace ground = drivers::mavlink::ground;

namespace mav = drivers::mavlink;

GroundStation::GroundStation(const mav::SecretKey& key, uint8_t sysid, uint8_t compid,
                             uint8_t target_system, uint8_t target_component)
    : encoder_(sysid, compid),
      target_system_(target_system),
      target_component_(target_component),
      mission_(target_system, target_component) {
  encoder_.enable_signing(key, ground::kGroundLinkId);
  parser_.enable_signing(key, true);
}

bool GroundStation::encode_command(ipc::CommandType command, std::vector<uint8_t>& out) {
  mav::CommandLong c;
  c.target_system = target_system_;
  c.target_component = target_component_;
  switch (command) {
    case ipc::CommandType::kLearn:
      c.command = ground::kCmdUser1;
      c.param1 = ground::kUser1Learn;
      break;
    case ipc::CommandType::kReturn:
      c.command = ground::kCmdReturnToLaunch;
      break;
    case ipc::CommandType::kHold:
      c.command = ground::kCmdPauseContinue;
      c.param1 = 0.0f;
      break;
    case ipc::CommandType::kResume:
      c.command = ground::kCmdPauseContinue;
      c.param1 = 1.0f;
      break;
    case ipc::CommandType::kReleaseToPilot:
      c.command = ground::kCmdGuidedEnable;
      c.param1 = 0.0f;
      break;
    case ipc::CommandType::kTakeAuthority:
      c.command = ground::kCmdGuidedEnable;
      c.param1 = 1.0f;
      break;
    case ipc::CommandType::kStartMission:
      c.command = ground::kCmdMissionStart;
      break;
    default:
      return false;
  }
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t len = encoder_.encode(c, buf);
  out.insert(out.end(), buf, buf + len);
  return true;
}

void GroundStation::heartbeat(std::vector<uint8_t>& out) {
  mav::Heartbeat hb;
  hb.type = mav::kMavTypeGcs;
  hb.autopilot = mav::kMavAutopilotInvalid;
  hb.system_status = ground::kMavStateActive;
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t len = encoder_.encode(hb, buf);
  out.insert(out.end(), buf, buf + len);
}

// STATUSTEXT, reassembled where it comes in chunks (status_text_assembler.hpp).
void GroundStation::on_text(const mav::StatusText& t) {
  std::string line;
  if (!texts_.push(t, line)) {
    return;
  }
  view_.texts.push_back(std::move(line));
  ++view_.texts_total;
  if (view_.texts.size() > 50) {
    view_.texts.erase(view_.texts.begin());
  }
}

void GroundStation::on_bytes(const uint8_t* data, std::size_t n, int64_t now_ns) {
  view_.bytes_in += n;
  mav::Frame f;
  for (std::size_t off = 0; off < n;) {
    off += parser_.push(data + off, n - off);
    while (parser_.next(f)) {
      if (f.sysid != target_system_ || f.compid != target_component_) {
        continue;
      }
      ++view_.frames;
      view_.heard = true;
      view_.last_heard_ns = now_ns;
      mav::Heartbeat hb;
      mav::NamedValueFloat v;
      mav::StatusText t;
      mav::CommandAck ack;
      if (mav::decode(f, hb)) {
        view_.state = static_cast<ipc::ControlState>(hb.custom_mode);
      } else if (mav::decode(f, v)) {
        view_.values[std::string(v.name, strnlen(v.name, sizeof(v.name)))] = v.value;
      } else if (mav::decode(f, t)) {
        on_text(t);
      } else if (mav::decode(f, ack)) {
        acks_.push_back(CommandResult{ack.command, ack.result});
      } else if (f.msgid == mav::MissionRequestInt::kId || f.msgid == mav::MissionAck::kId) {
        drivers::mission::append_frames(encoder_, replies_, [&](drivers::mission::Outbox& box) {
          mission_.on_frame(f, now_ns, box);
        });
      }
    }
  }
  const auto& s = parser_.stats();
  view_.rejected = s.unsigned_rejected + s.bad_signatures + s.replays;
}

void GroundStation::upload_mission(const drivers::mission::Mission& mission, int64_t now_ns) {
  mission_.start(mission, now_ns);
}

void GroundStation::poll(int64_t now_ns, std::vector<uint8_t>& out) {
  out.insert(out.end(), replies_.begin(), replies_.end());
  replies_.clear();
  drivers::mission::append_frames(
      encoder_, out, [&](drivers::mission::Outbox& box) { mission_.poll(now_ns, box); });
}

bool GroundStation::take_ack(CommandResult& out) {
  if (acks_.empty()) {
    return false;
  }
  out = acks_.front();
  acks_.erase(acks_.begin());
  return true;
}

std::optional<ipc::CommandType> GroundStation::parse_command(const std::string& w) {
  if (w == "learn") return ipc::CommandType::kLearn;
  if (w == "return") return ipc::CommandType::kReturn;
  if (w == "hold") return ipc::CommandType::kHold;
  if (w == "resume") return ipc::CommandType::kResume;
  if (w == "release") return ipc::CommandType::kReleaseToPilot;
  if (w == "take") return ipc::CommandType::kTakeAuthority;
  if (w == "mission") return ipc::CommandType::kStartMission;
  return std::nullopt;
}

}  // namespace homeward::gcs
