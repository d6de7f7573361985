#include "homeward/hil/px4_sitl.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::hil {

namespace mav = drivers::mavlink;
using drivers::FlightMode;

std::vector<Px4Parameter> px4_sitl_parameters(const FirmwareParams& scenario) {
  std::vector<Px4Parameter> given;
  const auto values = scenario.values(true);
  for (const auto& name : scenario.px4_given) {
    for (const auto& [key, value] : values) {
      if (key == name) {
        given.push_back({key, value});
      }
    }
  }
  // The bench's wiring: rcS gives instance N the system id N + 1; homeward talks to system 1.
  given.push_back({"MAV_SYS_ID", 1.0});
  return with_overrides(read_px4_parameter_file(px4_homeward_params_path()), given);
}

Px4Sitl::Px4Sitl(const SimAutopilotConfig& config, const VehicleConfig& vehicle, const Site& site,
                 const std::string& work_dir, BenchClock clock) {
  const std::vector<Px4Parameter> parameters = px4_sitl_parameters(config.params);
  for (const auto& p : parameters) {
    if (p.name == "COM_OF_LOSS_T") {
      of_loss_timeout_s_ = p.value;
    }
  }
  Px4SitlConfig sitl = config.px4_sitl;
  const bool wall_clock = clock == BenchClock::kWallClock;
  if (wall_clock) {
    sitl.real_time_factor = 0.0;  // the bench's own clock paces every step
  }
  if (sitl.companion == "serial" || (sitl.companion == "auto" && wall_clock)) {
    serial_ = SitlCompanionPort::pty();
  }
  physics_ = std::make_unique<Px4SitlPhysics>(sitl, vehicle, site, work_dir, parameters,
                                              serial_ ? serial_->device() : std::string());
  companion_.set_peer("127.0.0.1:" + std::to_string(physics_->companion_port()));
  pilot_.set_peer("127.0.0.1:" + std::to_string(physics_->gcs_port()));
  event(0,
        serial_ ? "companion wired to PX4's serial MAVLink (" + serial_->device() + ", 921600)"
                : "companion on PX4's onboard UDP link (port " +
                      std::to_string(physics_->companion_port()) + ")",
        false);
}

void Px4Sitl::companion_send(const uint8_t* data, std::size_t n) {
  if (serial_) {
    serial_->write(data, n);
  } else {
    companion_.send(data, n);
  }
}

std::size_t Px4Sitl::companion_receive(uint8_t* data, std::size_t n) {
  if (serial_) {
    return static_cast<std::size_t>(serial_->read(data, n));
  }
  return companion_.receive(data, n);
}

void Px4Sitl::step(int64_t now_ns, double dt_s, VehicleModel& vehicle) {
  step_debt_s_ += dt_s;
  while (step_debt_s_ >= Px4SitlPhysics::kStepS * (1.0 - 1e-6)) {
    physics_->step(vehicle);
    step_debt_s_ -= Px4SitlPhysics::kStepS;
  }
  pilot_io(now_ns);
}

template <class M>
void Px4Sitl::pilot_send(const M& m) {
  uint8_t buf[mav::kMaxFrameLength];
  pilot_.send(buf, pilot_encoder_.encode(m, buf));
}

void Px4Sitl::pilot_io(int64_t now_ns) {
  uint8_t in[8192];
  for (std::size_t got; (got = pilot_.receive(in, sizeof(in))) > 0;) {
    for (std::size_t off = 0; off < got;) {
      off += pilot_parser_.push(in + off, got - off);
      mav::Frame f;
      while (pilot_parser_.next(f)) {
        on_pilot_frame(f, now_ns);
      }
    }
  }
  if (now_ns >= next_heartbeat_ns_) {
    mav::Heartbeat hb;  // the ground station is there: PX4's GCS link answers its first peer
    hb.type = mav::kMavTypeGcs;
    hb.autopilot = mav::kMavAutopilotInvalid;
    pilot_send(hb);
    next_heartbeat_ns_ = now_ns + kNsPerSecond;
  }
  // Once the mission flies the pilot holds the transmitter, sticks centred: PX4's altitude and
  // position modes need manual control (SITL takes it as a joystick, COM_RC_IN_MODE 1), and
  // refuse the pilot's switch without it.
  if (flown_ && now_ns >= next_sticks_ns_) {
    mav::ManualControl sticks;
    sticks.target = 1;
    sticks.z = 500;
    pilot_send(sticks);
    next_sticks_ns_ = now_ns + kNsPerSecond / 20;
  }
  // The pilot arms on the pad once PX4 runs its modules and the pre-arm checks let them (a
  // refusal is immediate, with the reason in STATUSTEXT), and again if PX4 disarmed for want of
  // a take-off (COM_DISARM_PRFLT) before the mission started.
  if (!armed_ && !flown_ && gps_ok_ && physics_->in_lockstep() && now_ns >= next_arm_ns_ &&
      custom_mode_ != 0xFFFFFFFF) {
    mav::CommandLong c;
    c.command = mav::kCmdComponentArmDisarm;
    c.target_system = 1;
    c.target_component = 1;
    c.param1 = 1.0f;
    pilot_send(c);
    next_arm_ns_ = now_ns + 2 * kNsPerSecond;
  }
}

void Px4Sitl::event(int64_t now_ns, const std::string& text, bool failsafe) {
  events_.push_back(AutopilotEvent{now_ns, text, failsafe});
}

void Px4Sitl::on_pilot_frame(const mav::Frame& f, int64_t now_ns) {
  if (f.sysid != 1 || f.compid != mav::kCompAutopilot) {
    return;
  }
  mav::Heartbeat hb;
  mav::StatusText st;
  mav::MissionItemReached reached;
  mav::CommandAck ack;
  if (mav::decode(f, hb)) {
    on_heartbeat(hb.custom_mode, (hb.base_mode & mav::kModeFlagSafetyArmed) != 0, now_ns);
  } else if (mav::decode(f, st)) {
    std::string text;
    if (!pilot_texts_.push(st, text)) {
      return;
    }
    // commander's "Failsafe activated" (v1.15.4) comes as it acts, ahead of the HEARTBEAT
    // that shows the failsafe's mode (up to a second later on the 1 Hz stream).
    event(now_ns, "firmware: " + text, text.rfind("Failsafe activated", 0) == 0);
    // v1.15.4 sends no MISSION_ITEM_REACHED on its links (measured); its navigator says this
    // when the last item is reached (mission.cpp), and then holds in AUTO.LOITER.
    if (text.rfind("Mission finished", 0) == 0 && !mission_done_) {
      mission_done_ = true;
      event(now_ns, "mission: last waypoint reached", false);
    }
  } else if (mav::decode(f, reached)) {
    on_item_reached(reached.seq, now_ns);
  } else if (mav::decode(f, ack) && ack.result != mav::kResultAccepted &&
             ack.command != mav::kCmdComponentArmDisarm) {  // STATUSTEXT says why
    event(now_ns,
          "firmware: the ground station's command " + std::to_string(ack.command) +
              " refused (MAV_RESULT " + std::to_string(ack.result) + ")",
          false);
  }
}

// A mode nobody on the bench or the companion asked for, once the vehicle flies, is the
// firmware's own failsafe (the offboard loss's COM_OBL_RC_ACT, the position loss's
// COM_POSCTL_NAVL, a battery's LAND; PX4 v1.15 says why in its events protocol, not in
// STATUSTEXT), except the hold that ends a finished mission.
void Px4Sitl::on_heartbeat(uint32_t custom_mode, bool armed, int64_t now_ns) {
  if (armed != armed_) {
    event(now_ns, armed ? "armed" : "disarmed", false);
    armed_ = armed;
  }
  if (custom_mode == custom_mode_) {
    return;
  }
  const FlightMode mode = drivers::decode_custom_mode(drivers::AutopilotProfile::kPx4, custom_mode);
  if (custom_mode_ != 0xFFFFFFFF) {
    const bool mission_end =
        mode == FlightMode::kLoiter && mode_ == FlightMode::kMission && mission_done_;
    const bool failsafe = flown_ && mode != asked_ && !mission_end;
    event(now_ns,
          drivers::px4_mode_name(custom_mode_) + " -> " + drivers::px4_mode_name(custom_mode) +
              (failsafe ? ": PX4's failsafe" : ""),
          failsafe);
  }
  custom_mode_ = custom_mode;
  mode_ = mode;
  flown_ = flown_ || mode == FlightMode::kMission;
}

void Px4Sitl::on_item_reached(int seq, int64_t now_ns) {
  if (mission_count_ > 0 && seq + 1 == mission_count_ && !mission_done_) {
    mission_done_ = true;
    event(now_ns, "mission: last waypoint reached", false);
  }
}

void Px4Sitl::watch_companion(const uint8_t* data, std::size_t n, int64_t) {
  for (std::size_t off = 0; off < n;) {
    off += companion_parser_.push(data + off, n - off);
    mav::Frame f;
    while (companion_parser_.next(f)) {
      mav::MissionCount count;
      mav::CommandLong cmd;
      if (mav::decode(f, count)) {
        mission_count_ = count.count;
        mission_done_ = false;
      } else if (mav::decode(f, cmd) && cmd.command == mav::kCmdDoSetMode) {
        ++mode_commands_;
        const uint32_t cm =
            (static_cast<uint32_t>(cmd.param2) << 16) | (static_cast<uint32_t>(cmd.param3) << 24);
        asked_ = drivers::decode_custom_mode(drivers::AutopilotProfile::kPx4, cm);
      }
    }
  }
}

// PX4's answers to homeward, for the report: a refused command is the firmware's decision.
void Px4Sitl::watch_firmware(const uint8_t* data, std::size_t n, int64_t now_ns) {
  for (std::size_t off = 0; off < n;) {
    off += firmware_parser_.push(data + off, n - off);
    mav::Frame f;
    while (firmware_parser_.next(f)) {
      mav::CommandAck ack;
      if (mav::decode(f, ack) && ack.result != 0 && ack.result != 5) {  // not ACCEPTED, IN_PROGRESS
        event(now_ns,
              "firmware: command " + std::to_string(ack.command) + " refused (MAV_RESULT " +
                  std::to_string(ack.result) + ")",
              false);
      }
    }
  }
}

void Px4Sitl::receive(const uint8_t* data, std::size_t n, int64_t now_ns) {
  if (n == 0) {
    return;
  }
  watch_companion(data, n, now_ns);
  companion_send(data, n);
}

void Px4Sitl::transmit(int64_t now_ns, const VehicleTruth&, std::vector<uint8_t>& out) {
  uint8_t in[8192];
  for (std::size_t got; (got = companion_receive(in, sizeof(in))) > 0;) {
    out.insert(out.end(), in, in + got);
    watch_firmware(in, got, now_ns);
  }
  link_faults_.append(now_ns, out);
}

void Px4Sitl::set_attitude_silent(bool silent) {
  const mav::CommandLong c = attitude_interval_command(silent);
  uint8_t buf[mav::kMaxFrameLength];
  companion_send(buf, pilot_encoder_.encode(c, buf));
}

void Px4Sitl::set_gps_available(bool available, int64_t now_ns) {
  physics_->set_gps(available);
  gps_ok_ = available;
  event(now_ns, available ? "GPS: back (HIL_GPS fix 3)" : "GPS: no fix (HIL_GPS fix 0)", false);
}

void Px4Sitl::pilot_set_mode(FlightMode mode) {
  mav::CommandLong c;
  c.command = mav::kCmdDoSetMode;
  c.target_system = 1;
  c.target_component = 1;
  c.param1 = mav::kModeFlagCustomModeEnabled;
  drivers::set_mode_params(drivers::AutopilotProfile::kPx4, mode, c.param2, c.param3);
  asked_ = mode;
  pilot_send(c);
}

bool Px4Sitl::pilot_mode_switch(FlightMode mode, int64_t now_ns) {
  pilot_set_mode(mode);
  event(now_ns,
        drivers::px4_mode_name(drivers::encode_custom_mode(drivers::AutopilotProfile::kPx4, mode)) +
            ": " + SimAutopilot::kPilotSwitchReason,
        false);
  return true;  // the firmware's HEARTBEAT says whether it took it
}

// The battery failsafe's LAND, as the ground station's DO_SET_MODE: PX4 v1.15.4's own battery
// failsafe, reached by emptying the simulated pack (MAV_CMD_INJECT_FAILURE, SYSTEM_BATTERY OFF,
// SYS_FAILURE_EN 1), said "Failsafe activated" 2.7 s after and "Low battery level" 3.6 s after,
// then left homeward flying OFFBOARD home for 12 s more without a mode change (the pack's state
// of charge is filtered on its way to COM_LOW_BAT_ACT's critical level): too slow, and too
// dependent on that filter, for a row that times homeward's answer to the mode change.
void Px4Sitl::failsafe_land(int64_t now_ns, const std::string& why) {
  pilot_set_mode(FlightMode::kLand);
  event(now_ns, "AUTO.LAND from the ground station, as the " + why, true);
}

}  // namespace homeward::hil
