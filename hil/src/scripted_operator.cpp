#include "homeward/hil/scripted_operator.hpp"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/drivers/mavlink/ground_protocol.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/gcs/waypoint_file.hpp"

namespace homeward::hil {

namespace fs = std::filesystem;

drivers::mavlink::SecretKey write_ground_key(const std::string& path) {
  std::random_device rd;
  std::string hex;
  for (int i = 0; i < 32; ++i) {
    char b[3];
    std::snprintf(b, sizeof(b), "%02x", rd() & 0xFF);
    hex += b;
  }
  {
    std::ofstream out(path, std::ios::trunc);
    out << hex << "\n";
  }
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace);
  return drivers::mavlink::read_signing_key_file(path);
}

ScriptedOperator::ScriptedOperator(const std::string& key_path)
    : key_path_(key_path),
      key_(write_ground_key(key_path)),
      station_(key_),
      socket_("127.0.0.1:0"),
      in_(4096) {}

void ScriptedOperator::tick(int64_t t, bool link_down) {
  for (std::size_t n; (n = socket_.receive(in_.data(), in_.size())) > 0;) {
    if (!link_down) {
      station_.on_bytes(in_.data(), n, t);
    }
  }
  read_texts(t);
  gcs::CommandResult ack;
  while (station_.take_ack(ack)) {
    if (ack.result == 0) {  // MAV_RESULT_ACCEPTED
      ++accepted_commands_;
    } else {
      ++refused_commands_;
      std::printf("[%7.2f s] operator: command %u refused (MAV_RESULT %u)\n", ns_to_seconds(t),
                  static_cast<unsigned>(ack.command), static_cast<unsigned>(ack.result));
      if (ack.command == drivers::mavlink::ground::kCmdMissionStart && ack.result == 1) {
        start_retry_ns_ = t + 2 * kNsPerSecond;  // TEMPORARILY_REJECTED: ask again shortly
      }
    }
  }
  if (start_retry_ns_ >= 0 && t >= start_retry_ns_ && !link_down) {
    start_retry_ns_ = -1;
    say(ipc::CommandType::kStartMission);
  }
  if (link_down) {
    return;
  }
  out_.clear();
  if (t >= next_heartbeat_) {
    station_.heartbeat(out_);
    next_heartbeat_ = t + kNsPerSecond;
  }
  station_.poll(t, out_);
  if (!out_.empty()) {
    socket_.send(out_.data(), out_.size());
  }
}

void ScriptedOperator::say(ipc::CommandType command) {
  out_.clear();
  station_.encode_command(command, out_);
  socket_.send(out_.data(), out_.size());
}

void ScriptedOperator::upload_route(const drivers::mission::Mission& route,
                                    const std::string& plan_path, int64_t t) {
  gcs::write_waypoint_file(plan_path, route);
  station_.upload_mission(gcs::read_waypoint_file(plan_path), t);
}

// The companion's STATUSTEXT lines as they come: the mission's, the telemetry's and the
// firmware's are printed, as an operator reads them off the station's screen.
void ScriptedOperator::read_texts(int64_t t) {
  const auto& v = station_.vehicle();
  const std::size_t first = v.first_text_after(texts_seen_);
  texts_seen_ = v.texts_total;
  for (std::size_t i = first; i < v.texts.size(); ++i) {
    namespace ground = drivers::mavlink::ground;
    const std::string& line = v.texts[i];
    const auto starts = [&](const char* prefix) { return line.rfind(prefix, 0) == 0; };
    if (starts("mission:") || starts("telemetry") || starts(ground::kFirmwareValuesText) ||
        starts("not read") || starts(ground::kFirmwareRefusedText)) {
      std::printf("[%7.2f s] operator: %s\n", ns_to_seconds(t), line.c_str());
    }
    accepted_ = accepted_ || starts(ground::kMissionAcceptedText);
    if (starts(ground::kFirmwareValuesText)) {
      firmware_parameters_ = line.substr(std::strlen(ground::kFirmwareValuesText));
    } else if (starts(ground::kFirmwareRefusedText)) {
      firmware_problem_ = line.substr(std::strlen(ground::kFirmwareRefusedText));
    }
  }
}

}  // namespace homeward::hil
