// homeward-gcs: the operator's ground station for homeward-control's ground link (signed
// MAVLink 2 over UDP).
//   homeward-gcs --key FILE                  a live display, refreshed twice a second; type
//                                            learn, return, hold, resume, release, take,
//                                            mission or quit
//   homeward-gcs --key FILE return           one command, acknowledged (exit 0 if accepted)
//   homeward-gcs --key FILE status --json    one status report for scripts
//   homeward-gcs --key FILE upload W.txt     a waypoint mission (QGC WPL 110) to the autopilot,
//                                            through the companion (exit 0 once it accepted)

#include <poll.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "homeward/common/clock.hpp"
#include "homeward/common/logging.hpp"
#include "homeward/drivers/mavlink/ground_protocol.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/gcs/ground_station.hpp"
#include "homeward/gcs/waypoint_file.hpp"
#include "homeward/ipc/control_status.hpp"

namespace {

using homeward::gcs::GroundStation;
using homeward::gcs::VehicleView;

void pump(GroundStation& gs, homeward::drivers::UdpSocket& sock, int timeout_ms) {
  uint8_t buf[4096];
  for (std::size_t n; (n = sock.receive(buf, sizeof(buf), timeout_ms)) > 0; timeout_ms = 0) {
    gs.on_bytes(buf, n, homeward::monotonic_now_ns());
  }
}

float value(const VehicleView& v, const char* name, float fallback = -1.0f) {
  const auto it = v.values.find(name);
  return it == v.values.end() ? fallback : it->second;
}

// The link as the operator should read it: frames that arrive but fail the signature are a
// wrong key, not silence.
std::string link_word(const VehicleView& v) {
  if (!v.heard) {
    return v.rejected > 0 ? "WRONG KEY? " + std::to_string(v.rejected) +
                                " frames from the vehicle failed the signature check"
                          : "NOT HEARD (no vehicle state received)";
  }
  const double age = homeward::ns_to_seconds(homeward::monotonic_now_ns() - v.last_heard_ns);
  return age > 3.0 ? "LINK LOST" : "link ok";
}

std::string status_json(const VehicleView& v) {
  namespace g = homeward::drivers::mavlink::ground;
  char buf[640];
  // Nothing heard: no state, rather than the IDLE a default view would claim.
  const std::string state =
      v.heard ? std::string("\"") + homeward::ipc::to_string(v.state) + "\"" : "null";
  std::snprintf(buf, sizeof(buf),
                "{\"heard\": %s, \"link\": \"%s\", \"state\": %s, \"phase\": %.0f, "
                "\"localized\": %s, \"inliers\": %.0f, \"cross_track_m\": %.2f, "
                "\"distance_to_home_m\": %.1f, \"safety_flags\": %.0f, \"snapshot_age_ms\": "
                "%.0f, \"rejected_by_vehicle\": %.0f, \"frames\": %llu, "
                "\"rejected_from_vehicle\": %llu}",
                v.heard ? "true" : "false", link_word(v).c_str(), state.c_str(),
                value(v, g::kPhase), value(v, g::kLocalized) > 0.5f ? "true" : "false",
                value(v, g::kInliers), value(v, g::kCrossTrack), value(v, g::kHomeDist),
                value(v, g::kFlags), value(v, g::kSnapAge), value(v, g::kRejected),
                static_cast<unsigned long long>(v.frames),
                static_cast<unsigned long long>(v.rejected));
  return buf;
}

constexpr int kRecentLines = 6;

// The status block: always the same number of lines, each cleared to its end ("\033[K"), so
// that redrawing it in place leaves the prompt line below, and what the operator is typing on
// it, as it is.
void draw_status(const VehicleView& v, const std::string& vehicle, const std::string& note) {
  namespace g = homeward::drivers::mavlink::ground;
  std::printf("homeward-gcs  vehicle %s  %s\033[K\n\033[K\n", vehicle.c_str(),
              link_word(v).c_str());
  std::printf("  state         %s\033[K\n", v.heard ? homeward::ipc::to_string(v.state) : "-");
  std::printf("  localized     %s (%.0f inliers)\033[K\n",
              value(v, g::kLocalized) > 0.5f ? "yes" : "no", value(v, g::kInliers));
  std::printf("  cross-track   %.2f m\033[K\n", value(v, g::kCrossTrack));
  std::printf("  to home       %.1f m along the route\033[K\n", value(v, g::kHomeDist));
  std::printf("  snapshot age  %.0f ms\033[K\n", value(v, g::kSnapAge));
  std::printf("  safety flags  0x%x\033[K\n", static_cast<unsigned>(value(v, g::kFlags, 0.0f)));
  std::printf(
      "  link          %.0f frames/s accepted by the vehicle, %.0f rejected; %llu B in\033[K\n",
      value(v, g::kLinkRx), value(v, g::kRejected), static_cast<unsigned long long>(v.bytes_in));
  std::printf("\033[K\n  recent:\033[K\n");
  const std::size_t first = v.texts.size() > kRecentLines ? v.texts.size() - kRecentLines : 0;
  for (std::size_t i = 0; i < kRecentLines; ++i) {
    std::printf("    %s\033[K\n", first + i < v.texts.size() ? v.texts[first + i].c_str() : "");
  }
  std::printf("\033[K\n%s\033[K\n", note.c_str());
}

// The whole screen, once (and after a command): the status block and the prompt.
void draw(const VehicleView& v, const std::string& vehicle, const std::string& note) {
  std::printf("\033[H\033[2J");
  draw_status(v, vehicle, note);
  std::printf("> learn | return | hold | resume | release | take | mission | quit: ");
  std::fflush(stdout);
}

// The status block only, with the cursor saved and restored around it (DEC's ESC 7 / ESC 8).
void redraw_status(const VehicleView& v, const std::string& vehicle, const std::string& note) {
  std::printf("\0337\033[H");
  draw_status(v, vehicle, note);
  std::printf("\0338");
  std::fflush(stdout);
}

// What the companion's COMMAND_ACK said (MAV_RESULT), as the operator reads it.
const char* verdict_text(int r) {
  switch (r) {
    case 0:
      return "accepted";
    case 1:
      return "temporarily rejected (a mode switch is in flight, the autopilot's telemetry is "
             "missing, or the autopilot is not heard; try again)";
    case 2:
      return "denied (not in this state)";
    case 3:
      return "unsupported";
    case 4:
      return "failed (control gave no verdict)";
    default:
      return r < 0 ? "no acknowledgement" : "refused";
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-gcs: the operator's ground station"};
  std::string key_file;
  std::string vehicle = "127.0.0.1:14551";
  std::string bind = "0.0.0.0:14550";
  std::string word;
  bool json = false;
  app.add_option("--key", key_file, "the link's signing key (64 hex digits, chmod 600)")
      ->required();
  app.add_option("--vehicle", vehicle, "the companion's ground link, host:port");
  app.add_option("--bind", bind, "this station's address, host:port");
  std::string file;
  app.add_option("command", word,
                 "learn, return, hold, resume, release, take, mission, status, or upload FILE; "
                 "none: the live display");
  app.add_option("file", file, "with upload: the waypoint file (QGC WPL 110)");
  app.add_flag("--json", json, "with status: one JSON object");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember(homeward::log_level_names()));
  CLI11_PARSE(app, argc, argv);
  homeward::init_logging("homeward-gcs", log_level);
  try {
    // Every argument is checked before the socket is opened: the waypoint file read, the
    // command known.
    homeward::drivers::mission::Mission mission;
    if (word == "upload") {
      if (file.empty()) {
        spdlog::error("upload needs a waypoint file");
        return 2;
      }
      mission = homeward::gcs::read_waypoint_file(file);
    } else if (!word.empty() && word != "status" && !GroundStation::parse_command(word)) {
      spdlog::error("unknown command '{}'", word);
      return 2;
    }
    GroundStation gs(homeward::drivers::mavlink::read_signing_key_file(key_file));
    homeward::drivers::UdpSocket sock(bind);
    sock.set_peer(vehicle);
    std::vector<uint8_t> out;
    auto send_heartbeat = [&] {
      out.clear();
      gs.heartbeat(out);
      sock.send(out.data(), out.size());
    };
    auto command = [&](homeward::ipc::CommandType c) -> int {
      for (int attempt = 0; attempt < 4; ++attempt) {
        out.clear();
        gs.encode_command(c, out);
        sock.send(out.data(), out.size());
        const int64_t until = homeward::monotonic_now_ns() + 750'000'000;
        while (homeward::monotonic_now_ns() < until) {
          pump(gs, sock, 50);
          homeward::gcs::CommandResult r;
          while (gs.take_ack(r)) {
            return r.result;
          }
        }
      }
      return -1;
    };
    if (word == "status") {
      send_heartbeat();
      const int64_t until = homeward::monotonic_now_ns() + 2'000'000'000;
      while (homeward::monotonic_now_ns() < until && gs.vehicle().values.size() < 9) {
        pump(gs, sock, 100);
      }
      if (json) {
        std::printf("%s\n", status_json(gs.vehicle()).c_str());
      } else {
        draw(gs.vehicle(), vehicle, "");
        std::printf("\n");
      }
      return gs.vehicle().heard ? 0 : 1;
    }
    if (word == "upload") {
      send_heartbeat();
      const uint64_t texts_before = gs.vehicle().texts_total;
      gs.upload_mission(mission, homeward::monotonic_now_ns());
      const int64_t until = homeward::monotonic_now_ns() + 20'000'000'000;
      bool companion_has_it = false;
      while (homeward::monotonic_now_ns() < until) {
        pump(gs, sock, 20);
        out.clear();
        gs.poll(homeward::monotonic_now_ns(), out);
        if (!out.empty()) {
          sock.send(out.data(), out.size());
        }
        if (const auto r = gs.take_mission_result()) {
          if (*r == homeward::drivers::mission::kResultCancelled) {
            spdlog::error("upload: no answer from {} (is it running, with this key?)", vehicle);
            return 1;
          }
          if (*r != homeward::drivers::mission::kResultAccepted) {
            spdlog::error("upload: the companion refused it: {}",
                          homeward::drivers::mission::result_name(*r));
            return 1;
          }
          companion_has_it = true;
          std::printf("upload: %u items at the companion, relaying to the autopilot\n",
                      static_cast<unsigned>(mission.count));
        }
        const auto& texts = gs.vehicle().texts;
        for (std::size_t i = gs.vehicle().first_text_after(texts_before); i < texts.size(); ++i) {
          namespace ground = homeward::drivers::mavlink::ground;
          const bool accepted = texts[i].rfind(ground::kMissionAcceptedText, 0) == 0;
          if (accepted || texts[i].rfind(ground::kMissionRefusedText, 0) == 0) {
            std::printf("%s\n", texts[i].c_str());
            return accepted ? 0 : 1;
          }
        }
      }
      spdlog::error("upload: {}", companion_has_it ? "no word from the autopilot in 20 s"
                                                   : "no answer from the companion");
      return 1;
    }
    if (!word.empty()) {
      const auto c = GroundStation::parse_command(word);
      send_heartbeat();
      const int r = command(*c);
      if (r < 0) {
        spdlog::error("{}: no acknowledgement from {}", word, vehicle);
        return 1;
      }
      std::printf("%s: %s\n", word.c_str(), verdict_text(r));
      return r == 0 ? 0 : 1;
    }
    std::string note;
    int64_t next_draw = 0, next_heartbeat = 0;
    for (;;) {
      pump(gs, sock, 20);
      const int64_t now = homeward::monotonic_now_ns();
      if (now >= next_heartbeat) {
        send_heartbeat();
        next_heartbeat = now + 1'000'000'000;
      }
      if (now >= next_draw) {
        if (next_draw == 0) {
          draw(gs.vehicle(), vehicle, note);
        } else {
          redraw_status(gs.vehicle(), vehicle, note);
        }
        next_draw = now + 500'000'000;
      }
      pollfd p{STDIN_FILENO, POLLIN, 0};
      if (poll(&p, 1, 0) > 0) {
        std::string line;
        if (!std::getline(std::cin, line) || line == "quit") {
          return 0;
        }
        const auto c = GroundStation::parse_command(line);
        note = c ? line + ": " + verdict_text(command(*c)) : "unknown command: " + line;
        draw(gs.vehicle(), vehicle, note);  // a fresh prompt after the line the operator entered
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
