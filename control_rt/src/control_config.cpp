#include "homeward/control_rt/control_config.hpp"

#include <string>

namespace homeward::control {

void RtConfig::read(const ConfigNode& n) {
  n.read("rate_hz", rate_hz);
  n.read("priority", priority);
  n.read("cpu", cpu);
  n.read("lock_memory", lock_memory);
  n.read("prefault_stack_kib", prefault_stack_kib);
  n.read("allow_non_rt", allow_non_rt);
}

void RtConfig::validate(const ConfigNode& n) const {
  n.require(rate_hz >= 1.0 && rate_hz <= 1000.0, "rate_hz", "must be in [1, 1000] Hz");
  n.require(priority >= 1 && priority <= 99, "priority", "must be a SCHED_FIFO priority, 1-99");
  n.require(cpu >= -1, "cpu", "must be -1 (any) or a CPU number");
  n.require(prefault_stack_kib >= 16 && prefault_stack_kib <= 8192, "prefault_stack_kib",
            "must be in [16, 8192]");
}

void MissionLogicConfig::read(const ConfigNode& n) {
  n.read("gps_loss_confirm_s", gps_loss_confirm_s);
  n.read("arrival_radius_m", arrival_radius_m);
  n.read("status_rate_hz", status_rate_hz);
  n.read("min_return_altitude_m", min_return_altitude_m);
}

void MissionLogicConfig::validate(const ConfigNode& n) const {
  n.require(gps_loss_confirm_s >= 0.0, "gps_loss_confirm_s", "must be >= 0");
  n.require(arrival_radius_m > 0.0, "arrival_radius_m", "must be > 0");
  n.require(status_rate_hz > 0.0, "status_rate_hz", "must be > 0");
  n.require(min_return_altitude_m > 0.0, "min_return_altitude_m", "must be > 0");
}

void ControlConfig::read(const ConfigNode& n) {
  rt.read(n.section("rt"));
  mission.read(n.section("mission"));
  follower.read(n.section("follower"));
  gimbal_controller.read(n.section("gimbal_controller"));
  safety.read(n.section("safety"));
  authority.read(n.section("authority"));
  firmware_check.read(n.section("firmware_check"));
  autopilot.read(n.section("autopilot"));
  gimbal.read(n.section("gimbal"));
  apply_safety_timeouts();
  ground.read(n.section("ground"));
  n.section("flight_log").read("dir", flight_log_dir);
  const ConfigNode m = n.section("mount");
  std::array<double, 3> a{mount.p_mount_in_body.x(), mount.p_mount_in_body.y(),
                          mount.p_mount_in_body.z()};
  m.read("p_mount_in_body", a);
  mount.p_mount_in_body = Eigen::Vector3d(a[0], a[1], a[2]);
  a = {mount.p_sensor_in_mount.x(), mount.p_sensor_in_mount.y(), mount.p_sensor_in_mount.z()};
  m.read("p_sensor_in_mount", a);
  mount.p_sensor_in_mount = Eigen::Vector3d(a[0], a[1], a[2]);
}

void ControlConfig::validate(const ConfigNode& n) const {
  rt.validate(n.section("rt"));
  mission.validate(n.section("mission"));
  follower.validate(n.section("follower"));
  gimbal_controller.validate(n.section("gimbal_controller"));
  safety.validate(n.section("safety"));
  authority.validate(n.section("authority"));
  firmware_check.validate(n.section("firmware_check"));
  autopilot.validate(n.section("autopilot"));
  gimbal.validate(n.section("gimbal"));
  ground.validate(n.section("ground"));
  // The drivers' I/O threads run below the loop: above it, a driver would delay the very
  // cycle whose setpoint it is waiting to send.
  n.section("autopilot")
      .require(autopilot.io_priority < rt.priority, "io_priority", "must be below rt.priority");
  n.section("gimbal").require(gimbal.io_priority < rt.priority, "io_priority",
                              "must be below rt.priority");
  // One knob per concept: the links' liveness is the safety monitor's to judge.
  const ConfigNode ap = n.section("autopilot"), gb = n.section("gimbal");
  ap.require(!ap.has("link_timeout_s"), "link_timeout_s", "is safety.autopilot_timeout_s here");
  gb.require(!gb.has("offline_timeout_s"), "offline_timeout_s", "is safety.gimbal_timeout_s here");
  gb.require(!gb.has("status_timeout_s"), "status_timeout_s",
             "is safety.gimbal_status_timeout_s here");
  // Control must not release while the driver's last attempt can still switch the vehicle to
  // the offboard mode: its bound outlasts the driver's whole schedule.
  n.section("safety").require(
      safety.ack_timeout_s > mode_switch_schedule_s(autopilot), "ack_timeout_s",
      "must be longer than the driver's mode-switch schedule (PX4's offboard_stream_lead_s + a "
      "HEARTBEAT period + heartbeat_hold_s + command_attempts x command_retry_s = " +
          std::to_string(mode_switch_schedule_s(autopilot)) + " s)");
}

void ControlConfig::apply_safety_timeouts() {
  autopilot.link_timeout_s = safety.autopilot_timeout_s;
  gimbal.offline_timeout_s = safety.gimbal_timeout_s;
  gimbal.status_timeout_s = safety.gimbal_status_timeout_s;
}

double mode_switch_schedule_s(const drivers::AutopilotConfig& a) {
  // The autopilot's own HEARTBEAT period (1 Hz on both firmwares): the longest the driver waits
  // for a fresh one where MAV_CMD_REQUEST_MESSAGE goes unanswered.
  constexpr double kAutopilotHeartbeatPeriodS = 1.0;
  return a.stream_lead_s() + kAutopilotHeartbeatPeriodS + a.heartbeat_hold_s +
         a.command_attempts * a.command_retry_s;
}

ControlConfig load_control_config(const std::string& path) {
  return load_config<ControlConfig>(path);
}

}  // namespace homeward::control
