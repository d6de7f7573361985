#include "homeward/hil/ardupilot_sitl.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/hil/free_instance.hpp"
#include "homeward/hil/shipped_file.hpp"

namespace homeward::hil {

namespace fs = std::filesystem;
namespace mav = drivers::mavlink;
using drivers::FlightMode;

namespace {

// Opens a TCP port of SITL's, retrying while it starts (it listens within a second or two).
std::unique_ptr<drivers::SerialPort> connect_port(int port, ChildProcess& process,
                                                  const std::string& log) {
  auto p = std::make_unique<drivers::SerialPort>("tcp:127.0.0.1:" + std::to_string(port), 921600);
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (!p->open()) {
    if (!process.running()) {
      throw std::runtime_error("ArduPilot SITL exited with status " +
                               std::to_string(process.exit_code()) + " before it listened on " +
                               std::to_string(port) + " (see " + log + ")");
    }
    if (std::chrono::steady_clock::now() > give_up) {
      throw std::runtime_error("ArduPilot SITL never listened on TCP " + std::to_string(port) +
                               ": " + p->last_error() + " (see " + log + ")");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return p;
}

}  // namespace

std::string homeward_parm_path() { return shipped_file("config/ardupilot/homeward.parm"); }

double sitl_parameter(const FirmwareParams& params, const std::string& name, double given,
                      double fallback) {
  for (const auto& k : params.ardupilot_given) {
    if (k == name) {
      return given;
    }
  }
  std::ifstream f(homeward_parm_path());
  std::string key;
  double value = 0.0;
  for (std::string line; std::getline(f, line);) {
    std::istringstream in(line);
    if (in >> key >> value && key == name) {
      return value;
    }
  }
  return fallback;
}

ArduPilotSitl::ArduPilotSitl(const SimAutopilotConfig& config, const VehicleConfig& vehicle,
                             const Site& site, const std::string& work_dir, BenchClock clock)
    : config_(config), work_dir_(work_dir), frame_(config.sitl.frame, vehicle.mass_kg) {
  const std::string binary = find_ardupilot_sitl(config.sitl);
  if (binary.empty()) {
    const char* env = std::getenv("HOMEWARD_ARDUPILOT_SITL");
    throw std::runtime_error(
        env != nullptr && *env
            ? "ArduPilot SITL not found: HOMEWARD_ARDUPILOT_SITL=" + std::string(env) +
                  " is not an executable file"
            : std::string("ArduPilot SITL not found: set HOMEWARD_ARDUPILOT_SITL to the "
                          "arducopter binary (or place it at ../shared/tools/ardupilot-sitl/"
                          "arducopter beside the source tree)"));
  }
  fs::create_directories(work_dir);
  write_bench_parm(work_dir + "/bench.parm");
  const fs::path dir = fs::path(binary).parent_path();
  const std::string defaults = (dir / "copter.parm").string() + "," +
                               (dir / "airsim-quadX.parm").string() + "," + homeward_parm_path() +
                               "," + work_dir + "/bench.parm";
  instance_ = claim_free_instance(config.sitl.instance, [this](int instance) {
    physics_ =
        std::make_unique<drivers::UdpSocket>("127.0.0.1:" + std::to_string(9002 + 10 * instance));
  });
  char home[96];
  // The bench's vehicle starts at the site's origin facing east (yaw 0 in ENU: heading 90).
  std::snprintf(home, sizeof(home), "%.7f,%.7f,%.2f,90", site.lat0_deg, site.lon0_deg, site.alt0_m);
  const std::string log = work_dir + "/arducopter.log";
  const bool wall_clock = clock == BenchClock::kWallClock;
  companion_ =
      wall_clock ? SitlCompanionPort::pty() : SitlCompanionPort::tcp(5762 + 10 * instance_);
  // --speedup: SITL sleeps to keep at most this many times real time (SIM_Aircraft's
  // time_advance). The bench owns the clock either way (SITL steps only when it answers, and on
  // the wall clock it answers as its ticks come due), so SITL must never sleep on its own: a
  // second pacer out of phase with the bench's makes the steps late: with --speedup 1, 91,428
  // of a 234 s run's 117,000 bench steps were late, 148 without it.
  std::vector<std::string> args = {
      binary,   "--model", "JSON:127.0.0.1",          "--speedup", "100",    "--defaults",
      defaults, "-I",      std::to_string(instance_), "--wipe",    "--home", home};
  for (const auto& a : companion_->sitl_arguments()) {
    args.push_back(a);
  }
  process_ = std::make_unique<ChildProcess>(args, log, work_dir);
  // SERIAL0 first: the firmware does not start until a client is there. SERIAL1's TCP port
  // opens once the firmware has booted, which takes physics steps: step() connects it.
  pilot_ = connect_port(5760 + 10 * instance_, *process_, log);
}

ArduPilotSitl::~ArduPilotSitl() {
  if (process_) {
    process_->stop(2 * kNsPerSecond);  // SIGTERM, then SIGKILL: SITL does not always stop
  }
}

void ArduPilotSitl::write_bench_parm(const std::string& path) const {
  std::ofstream f(path);
  f << "# Written by the bench for this run: its physics rate and the scenario's firmware\n"
       "# parameters (bench.autopilot.params).\n";
  f << "SIM_RATE_HZ " << config_.sitl.rate_hz << "\n";
  const auto values = config_.params.values(false);
  for (const auto& k : config_.params.ardupilot_given) {
    for (const auto& [name, value] : values) {
      if (name == k) {
        f << name << " " << value << "\n";
      }
    }
  }
  if (!f) {
    throw std::runtime_error("cannot write " + path);
  }
}

void ArduPilotSitl::step(int64_t now_ns, double dt_s, VehicleModel& vehicle) {
  if (first_step_ns_ < 0) {
    first_step_ns_ = now_ns;
    if (companion_->connected()) {
      event(now_ns, "companion wired to SERIAL1 (pseudo-terminal)", false);
    }
  }
  pilot_io(now_ns);
  watch_guided_timeout(now_ns);
  // The companion's cable: plugged in as soon as the firmware listens.
  if (companion_->connect(now_ns)) {
    event(now_ns, "companion connected to SERIAL1", false);
  }
  step_debt_s_ += dt_s;
  const double h = 1.0 / config_.sitl.rate_hz;
  while (step_debt_s_ >= h * (1.0 - 1e-6)) {
    exchange_one(vehicle, h);
    step_debt_s_ -= h;
  }
}

void ArduPilotSitl::exchange_one(VehicleModel& vehicle, double h) {
  uint8_t buf[256];
  SitlServoPacket packet;
  const auto give_up =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(config_.sitl.step_timeout_s);
  for (;;) {
    const std::size_t n = physics_->receive(buf, sizeof(buf), 100);
    if (n == 0) {
      if (!process_->running()) {
        throw std::runtime_error("ArduPilot SITL exited with status " +
                                 std::to_string(process_->exit_code()) + " (see " + work_dir_ +
                                 "/arducopter.log)");
      }
      if (std::chrono::steady_clock::now() > give_up) {
        throw std::runtime_error("ArduPilot SITL sent no physics step for " +
                                 std::to_string(config_.sitl.step_timeout_s) + " s");
      }
      continue;
    }
    if (!parse_servo_packet(buf, n, packet)) {
      continue;  // not a servo packet
    }
    if (have_frame_ && packet.frame_count == last_frame_count_) {
      // SITL sent the same step again (it did not see the answer): answer it again.
      const std::string line = format_state(last_state_);
      physics_->send(reinterpret_cast<const uint8_t*>(line.data()), line.size());
      continue;
    }
    break;
  }
  last_frame_count_ = packet.frame_count;
  have_frame_ = true;
  const QuadWrench w = frame_.step(QuadFrame::commands_from_pwm(packet.pwm, config_.sitl.frame), h);
  vehicle.step_rigid(w, frame_.inertia(), frame_.angular_damping(), h);
  sim_time_s_ += h;
  last_state_ = sitl_state_of(vehicle.truth(), vehicle.specific_force_flu(), sim_time_s_);
  const std::string line = format_state(last_state_);
  physics_->send(reinterpret_cast<const uint8_t*>(line.data()), line.size());
  ++steps_;
}

template <class M>
void ArduPilotSitl::pilot_send(const M& m) {
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t n = pilot_encoder_.encode(m, buf);
  pilot_->write(buf, n, 5);
}

void ArduPilotSitl::pilot_command(uint16_t command, float p1, float p2) {
  mav::CommandLong c;
  c.command = command;
  c.target_system = 1;
  c.target_component = 1;
  c.param1 = p1;
  c.param2 = p2;
  pilot_send(c);
}

void ArduPilotSitl::pilot_io(int64_t now_ns) {
  uint8_t in[4096];
  for (ssize_t got; (got = pilot_->read(in, sizeof(in), 0)) > 0;) {
    for (std::size_t off = 0; off < static_cast<std::size_t>(got);) {
      off += pilot_parser_.push(in + off, static_cast<std::size_t>(got) - off);
      mav::Frame f;
      while (pilot_parser_.next(f)) {
        on_pilot_frame(f, now_ns);
      }
    }
  }
  if (now_ns >= next_heartbeat_ns_) {
    mav::Heartbeat hb;  // the ground station is there
    hb.type = mav::kMavTypeGcs;
    hb.autopilot = mav::kMavAutopilotInvalid;
    pilot_send(hb);
    next_heartbeat_ns_ = now_ns + kNsPerSecond;
  }
  // The pilot arms on the pad as soon as the pre-arm checks let them (the EKF must settle with
  // GPS first; the firmware says what it waits for in STATUSTEXT).
  if (!armed_ && gps_ok_ && now_ns >= next_arm_ns_ && now_ns - first_step_ns_ >= 5 * kNsPerSecond) {
    pilot_command(mav::kCmdComponentArmDisarm, 1.0f, 0.0f);
    next_arm_ns_ = now_ns + 2 * kNsPerSecond;
  }
}

void ArduPilotSitl::event(int64_t now_ns, const std::string& text, bool failsafe) {
  events_.push_back(AutopilotEvent{now_ns, text, failsafe});
}

void ArduPilotSitl::on_pilot_frame(const mav::Frame& f, int64_t now_ns) {
  if (f.sysid != 1) {
    return;
  }
  mav::Heartbeat hb;
  mav::StatusText st;
  mav::MissionItemReached reached;
  if (mav::decode(f, hb)) {
    if (hb.type == mav::kMavTypeGcs || hb.autopilot == mav::kMavAutopilotInvalid) {
      return;
    }
    const bool armed = (hb.base_mode & mav::kModeFlagSafetyArmed) != 0;
    if (armed != armed_) {
      event(now_ns, armed ? "armed" : "disarmed", false);
      armed_ = armed;
    }
    if (hb.custom_mode != custom_mode_) {
      if (custom_mode_ != 0xFFFFFFFF) {
        event(now_ns,
              std::string(drivers::ardupilot_mode_name(custom_mode_)) + " -> " +
                  drivers::ardupilot_mode_name(hb.custom_mode),
              false);
      }
      custom_mode_ = hb.custom_mode;
      mode_ = drivers::decode_custom_mode(drivers::AutopilotProfile::kArduPilot, hb.custom_mode);
    }
  } else if (mav::decode(f, st)) {
    std::string text;
    if (!pilot_texts_.push(st, text)) {
      return;
    }
    if (text.rfind("PreArm", 0) == 0 || text.rfind("Arm:", 0) == 0) {
      if (text != last_prearm_) {
        event(now_ns, "firmware: " + text, false);  // once per reason, not every retry
        last_prearm_ = text;
      }
      return;
    }
    const bool failsafe = text.find("ailsafe") != std::string::npos;
    event(now_ns, "firmware: " + text, failsafe);
    // ArduCopter's mode_auto.cpp says "Reached command #N" for each item it completes.
    int seq = -1;
    if (std::sscanf(text.c_str(), "Reached command #%d", &seq) == 1) {
      on_item_reached(seq, now_ns);
    }
  } else if (mav::decode(f, reached)) {
    on_item_reached(reached.seq, now_ns);
  }
}

void ArduPilotSitl::on_item_reached(int seq, int64_t now_ns) {
  if (mission_count_ > 0 && seq + 1 == mission_count_ && !mission_done_) {
    mission_done_ = true;
    event(now_ns, "mission: last waypoint reached", false);
  }
}

void ArduPilotSitl::watch_guided_timeout(int64_t now_ns) {
  // GUID_TIMEOUT: in GUIDED_NOGPS an attitude target older than this is replaced by level
  // attitude and zero climb, and the mode stays (mode_guided.cpp). The firmware says nothing
  // of it on any link, so the bench, which sees every byte the companion sends, reports it
  // from the rule itself.
  const bool stale = mode_ == FlightMode::kOffboard && last_target_ns_ >= 0 &&
                     now_ns - last_target_ns_ > seconds_to_ns(config_.params.guid_timeout_s);
  if (stale && !levelled_) {
    char line[96];
    std::snprintf(line, sizeof(line), "GUID_TIMEOUT: no attitude target for %.1f s, levelled",
                  config_.params.guid_timeout_s);
    event(now_ns, line, true);
  }
  levelled_ = stale;
}

void ArduPilotSitl::watch_companion(const uint8_t* data, std::size_t n, int64_t now_ns) {
  for (std::size_t off = 0; off < n;) {
    off += companion_parser_.push(data + off, n - off);
    mav::Frame f;
    while (companion_parser_.next(f)) {
      mav::MissionCount count;
      mav::CommandLong cmd;
      if (mav::decode(f, count)) {
        mission_count_ = count.count;
        mission_done_ = false;
      } else if (mav::decode(f, cmd) &&
                 (cmd.command == mav::kCmdDoSetMode || cmd.command == mav::kCmdMissionStart)) {
        ++mode_commands_;
      } else if (f.msgid == mav::SetAttitudeTarget::kId) {
        if (levelled_) {
          event(now_ns, "attitude targets resumed", false);
          levelled_ = false;
        }
        last_target_ns_ = now_ns;
      }
    }
  }
}

void ArduPilotSitl::receive(const uint8_t* data, std::size_t n, int64_t now_ns) {
  if (n == 0 || !companion_->connected()) {
    return;
  }
  watch_companion(data, n, now_ns);
  companion_->write(data, n);
}

void ArduPilotSitl::transmit(int64_t now_ns, const VehicleTruth&, std::vector<uint8_t>& out) {
  uint8_t in[4096];
  for (ssize_t got; (got = companion_->read(in, sizeof(in))) > 0;) {
    out.insert(out.end(), in, in + got);
  }
  link_faults_.append(now_ns, out);
}

void ArduPilotSitl::set_attitude_silent(bool silent) {
  if (!companion_->connected()) {
    return;
  }
  const mav::CommandLong c = attitude_interval_command(silent);
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t n = pilot_encoder_.encode(c, buf);
  companion_->write(buf, n);
}

void ArduPilotSitl::set_gps_available(bool available, int64_t now_ns) {
  mav::ParamSet p;
  p.target_system = 1;
  p.target_component = 1;
  std::strncpy(p.param_id, "SIM_GPS_DISABLE", sizeof(p.param_id));
  p.param_value = available ? 0.0f : 1.0f;
  p.param_type = 9;  // MAV_PARAM_TYPE_REAL32, as ArduPilot accepts for every parameter
  pilot_send(p);
  gps_ok_ = available;
  event(now_ns, available ? "GPS: back (SIM_GPS_DISABLE 0)" : "GPS: no fix (SIM_GPS_DISABLE 1)",
        false);
}

bool ArduPilotSitl::pilot_mode_switch(FlightMode mode, int64_t now_ns) {
  const uint32_t custom = drivers::encode_custom_mode(drivers::AutopilotProfile::kArduPilot, mode);
  pilot_command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, static_cast<float>(custom));
  event(now_ns,
        std::string(drivers::ardupilot_mode_name(custom)) + ": " + SimAutopilot::kPilotSwitchReason,
        false);
  return true;  // the firmware's HEARTBEAT says whether it took it
}

void ArduPilotSitl::failsafe_land(int64_t now_ns, const std::string& why) {
  pilot_command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled,
                static_cast<float>(drivers::encode_custom_mode(
                    drivers::AutopilotProfile::kArduPilot, FlightMode::kLand)));
  event(now_ns, "LAND: " + why, true);
}

}  // namespace homeward::hil
