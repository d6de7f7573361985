#pragma once
// The bench's autopilot: what PX4 or ArduPilot would be to homeward-control, speaking MAVLink 2
// through the drivers' codec. It estimates the vehicle's state as a real one would (GPS with a
// slowly wandering error, baro altitude, no horizontal position without GPS), and flies:
//   - HOLD (ArduPilot LOITER / PX4 AUTO.LOITER): position hold; needs GPS;
//   - MISSION (AUTO): take-off over the launch point, then the waypoints at the mission speed,
//     slowing for corners, holding at the last one; needs GPS;
//   - OFFBOARD (GUIDED_NOGPS / OFFBOARD): attitude, yaw rate and thrust from
//     SET_ATTITUDE_TARGET;
//   - MANUAL (ALT_HOLD / ALTCTL): the pilot's sticks centred: level, holding altitude;
//   - LAND.
// Its failsafes are the firmware's, each driven by the parameter it models (FirmwareParams,
// with the firmware's defaults; a scenario sets them under bench.autopilot.params):
//   - ArduPilot GUIDED_NOGPS, GUID_TIMEOUT [3 s]: an attitude target older than this is
//     replaced by level attitude and zero climb, and the mode does not change (mode_guided.cpp);
//   - ArduPilot EKF failsafe, FS_EKF_ACTION [1 = LAND; 2 = ALT_HOLD; 3 = LAND even in
//     STABILIZE]: a mode that needs a position (AUTO, LOITER, RTL) without GPS, once the
//     EKF's position variance has grown past FS_EKF_THRESH and stayed there for 1 s
//     (ekf_check.cpp: 10 checks at 10 Hz): ekf_failsafe_after_s after the loss, measured in
//     ArduCopter 4.5.7 SITL (its "EKF variance" 8.0-8.1 s after SIM_GPS_DISABLE, three runs);
//   - PX4 OFFBOARD, COM_OF_LOSS_T [1 s] then COM_OBL_RC_ACT [0 = Position; 1 Altitude,
//     2 Manual, 3 Return, 4 Land, 5 Hold]: Position and Hold fall back to Altitude, Return
//     to Land, when there is no position estimate (PX4's mode fallback);
//   - PX4 position loss in AUTO: EKF2 dead-reckons for EKF2_NOAID_TOUT [5 s] before it calls
//     its position invalid, and the failsafe acts COM_POS_FS_DELAY [1 s] after that, with
//     COM_POSCTL_NAVL [0 = Altitude with RC; 1 = Land] (PX4 v1.15.4 SITL on the bench: AUTO.LAND
//     5.92-5.96 s after HIL_GPS lost its fix, in AUTO.LOITER with no RC);
//   - the pilot's RC mode switch (pilot_mode_switch), refused for a mode that needs a position
//     the vehicle does not have, as both firmwares refuse it;
//   - the autopilot's own LAND (failsafe_land: a battery or RC failsafe, BATT_FS_LOW_ACT /
//     COM_LOW_BAT_ACT).
// While a failsafe is active its HEARTBEAT says MAV_STATE_CRITICAL, as the firmwares' do
// (ArduCopter vehicle_system_status(): any failsafe, failsafe.ekf raised on the variance in any
// mode; PX4 HEARTBEAT.hpp: vehicle_status.failsafe, cleared by a mode switch that the lost
// condition does not affect).
// Telemetry streams as the firmware streams it on a companion's port: ArduPilot sends only
// HEARTBEAT until asked (SRn_* are 0 on SERIAL1 with the defaults; GCS_MAVLINK serves
// MAV_CMD_SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM), PX4's onboard MAVLink instance streams
// its default set unasked (mavlink_main.cpp, MAVLINK_MODE_ONBOARD) and takes the same requests.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/autopilot/telemetry_streams.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/drivers/mission/mission_protocol.hpp"
#include "homeward/hil/autopilot_backend.hpp"
#include "homeward/hil/foreign_component.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/px4_sitl_config.hpp"
#include "homeward/hil/sitl_config.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {

/// The firmware parameters the simulated autopilot models, with the firmware's defaults
/// (ArduCopter 4.5.7, PX4 v1.15). YAML keys are the firmware's own names; the simulated
/// autopilot answers PARAM_REQUEST_READ with them as the firmware does.
struct FirmwareParams {
  // ArduPilot.
  double guid_timeout_s = 3.0;     // GUID_TIMEOUT
  int guid_options = 0;            // GUID_OPTIONS: bit 3 thrust as thrust (not flown here)
  int fs_ekf_action = 1;           // FS_EKF_ACTION: 1 LAND, 2 ALT_HOLD, 3 LAND always
  double fs_ekf_thresh = 0.8;      // FS_EKF_THRESH
  double angle_max_cdeg = 3000.0;  // ANGLE_MAX
  // The climb rates SET_ATTITUDE_TARGET's thrust 1 and 0 stand for in GUIDED_NOGPS, and the
  // climb rate's slew (ModeGuided::angle_control_start takes them from AC_WPNav): WPNAV_SPEED_UP,
  // WPNAV_SPEED_DN, WPNAV_ACCEL_Z, cm/s and cm/s/s.
  double wpnav_speed_up_cms = 250.0;
  double wpnav_speed_dn_cms = 150.0;
  double wpnav_accel_z_cmss = 100.0;
  // PX4.
  double of_loss_timeout_s = 1.0;  // COM_OF_LOSS_T
  int obl_rc_action = 0;           // COM_OBL_RC_ACT: 0 Position .. 5 Hold
  double pos_fs_delay_s = 1.0;     // COM_POS_FS_DELAY
  double noaid_timeout_us = 5e6;   // EKF2_NOAID_TOUT: dead reckoning before "no position"
  int posctl_navl = 0;             // COM_POSCTL_NAVL: 0 Altitude, 1 Land
  double thr_hover = 0.5;          // MPC_THR_HOVER, normalised
  double z_vel_max_up_mps = 3.0;   // MPC_Z_VEL_MAX_UP
  double z_vel_max_dn_mps = 1.5;   // MPC_Z_VEL_MAX_DN
  double tko_speed_mps = 1.5;      // MPC_TKO_SPEED: the take-off's climb rate
  double tko_ramp_s = 3.0;         // MPC_TKO_RAMP_T: the time to reach it
  // The parameters the scenario set, per firmware (a SITL run sets only these over
  // config/ardupilot/homeward.parm or config/px4/homeward.params).
  std::vector<std::string> ardupilot_given;
  std::vector<std::string> px4_given;

  /// Every modelled parameter of a profile, by the firmware's name, with its value.
  std::vector<std::pair<std::string, double>> values(bool px4) const;
  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct SimAutopilotConfig {
  std::string profile = "ardupilot";  // ardupilot | px4
  // sim: the simulated autopilot below; sitl: the profile's own firmware (ardupilot_sitl.hpp,
  // px4_sitl.hpp), which then flies and estimates on its own, and only `params` and `sitl` or
  // `px4_sitl` apply.
  std::string backend = "sim";
  SitlConfig sitl;
  Px4SitlConfig px4_sitl;
  double gps_sigma_m = 0.5;  // horizontal GPS error, standard deviation
  double gps_vertical_sigma_m = 0.8;
  double gps_tau_s = 30.0;            // how slowly the error wanders
  double ekf_failsafe_after_s = 8.0;  // ArduPilot: GPS loss to the EKF failsafe (see above)
  double baro_sigma_m = 0.05;
  double gps_rate_hz = 5.0;
  double attitude_rate_hz = 50.0;
  double position_rate_hz = 30.0;
  FirmwareParams params;
  double land_speed_mps = 0.7;
  double position_gain = 0.9;  // 1/s: position error to velocity
  double velocity_gain = 1.8;  // 1/s: velocity error to acceleration
  double altitude_gain = 1.0;
  double climb_gain = 3.0;
  double max_tilt_rad = 0.45;
  double max_accel_mps2 = 3.0;
  double waypoint_radius_m = 2.0;
  double corner_speed_mps = 1.5;
  double lookahead_m = 5.0;
  double max_yaw_rate_rad_s = 0.8;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// Where a SITL run of this autopilot works in a mission's output: OUT/px4 (PX4's ULogs in
/// OUT/px4/log) or OUT/sitl (ArduPilot's logs and EEPROM).
std::string firmware_work_dir(const SimAutopilotConfig& autopilot, const std::string& out_dir);

class SimAutopilot : public AutopilotBackend {
 public:
  SimAutopilot(const SimAutopilotConfig& config, const VehicleConfig& vehicle, uint32_t seed);

  /// The GPS mission the ground station uploaded: ENU waypoints at their altitude, flown in
  /// order after a vertical take-off to the first one's altitude.
  void set_mission(const std::vector<Eigen::Vector3d>& waypoints, double speed_mps);
  /// A new mission flown from where the vehicle is (no take-off), each leg at the given heading
  /// (condition-yaw items; empty: face the direction of travel). Restarts MISSION mode.
  void restart_mission(const std::vector<Eigen::Vector3d>& waypoints, double speed_mps,
                       const std::vector<double>& leg_yaw, int64_t now_ns);
  void set_gps_available(bool available, int64_t now_ns) override;
  /// Refuses a mode that needs a position, without GPS.
  bool pilot_mode_switch(drivers::FlightMode mode, int64_t now_ns) override;
  void failsafe_land(int64_t now_ns, const std::string& why) override;
  /// Telemetry faults on the companion's port: ATTITUDE stops while HEARTBEAT goes on
  /// (attitude_stream_stop); the next ATTITUDE carries a NaN yaw (telemetry_nan); another
  /// component on the vehicle's system id sends HEARTBEATs (foreign_heartbeat).
  void set_attitude_silent(bool silent) override { attitude_silent_ = silent; }
  void send_nan_attitude() override { nan_attitude_pending_ = true; }
  void set_foreign_component(bool on) override { foreign_.set_active(on); }
  /// The pilot's altitude mode that flies without GPS: ArduPilot ALT_HOLD, PX4 ALTCTL.
  static constexpr drivers::FlightMode kPilotMode = drivers::FlightMode::kAltitude;
  /// The reason its event gives for an RC mode switch (the real-time runner times the
  /// pilot_takeover fault from it).
  static constexpr const char* kPilotSwitchReason = "the pilot's RC mode switch";
  /// DO_SET_MODE and MISSION_START commands.
  uint64_t mode_commands() const override { return mode_commands_; }
  double offboard_loss_timeout_s() const override;
  bool gps_available() const override { return gps_ok_; }

  void step(int64_t now_ns, double dt_s, VehicleModel& vehicle) override {
    vehicle.step(control(now_ns, vehicle.truth(), dt_s), dt_s);
  }
  void receive(const uint8_t* data, std::size_t n, int64_t now_ns) override;
  void transmit(int64_t now_ns, const VehicleTruth& truth, std::vector<uint8_t>& out) override;
  /// The inner loops, once per physics step.
  ActuatorCommand control(int64_t now_ns, const VehicleTruth& truth, double dt_s);

  drivers::FlightMode mode() const override { return mode_; }
  bool armed() const override { return armed_; }
  bool mission_complete() const override { return mission_done_; }
  bool in_failsafe() const override { return failsafe_ != Failsafe::kNone; }
  const std::vector<AutopilotEvent>& events() const override { return events_; }
  const char* backend() const override { return "sim"; }
  const drivers::mavlink::ParserStats& parser_stats() const { return parser_.stats(); }

 private:
  enum class Failsafe { kNone, kLevel, kLand };
  // ArduPilot's AP_Mission: item 0 of an upload is home, not flown.
  bool item0_is_home() const { return profile_ == drivers::AutopilotProfile::kArduPilot; }
  void set_mode(drivers::FlightMode mode, int64_t now_ns, const std::string& why, bool failsafe);
  void answer_parameter(const drivers::mavlink::ParamRequestRead& request);
  double takeoff_height(int64_t now_ns);
  double climb_up_mps() const;
  double climb_down_mps() const;
  void handle(const drivers::mavlink::Frame& f, int64_t now_ns);
  void accept_uploaded_mission(int64_t now_ns);
  drivers::mavlink::MissionCurrent mission_current() const;
  void estimate(const VehicleTruth& truth, double dt);
  void check_position_failsafe(int64_t now_ns);
  ActuatorCommand fly(int64_t now_ns, const VehicleTruth& truth);
  ActuatorCommand offboard(int64_t now_ns, const VehicleTruth& truth);
  void offboard_lost(int64_t now_ns);
  ActuatorCommand position_control(const Eigen::Vector3d& p_target, const Eigen::Vector3d& v_ff,
                                   double yaw_target, bool have_yaw, const VehicleTruth& truth);
  ActuatorCommand vertical(double roll, double pitch, double yaw_rate, double climb,
                           const VehicleTruth& truth) const;

  SimAutopilotConfig config_;
  VehicleConfig vehicle_;
  drivers::AutopilotProfile profile_;
  std::mt19937 rng_;
  drivers::mavlink::Parser parser_;
  drivers::mavlink::Encoder encoder_;
  drivers::mission::MissionReceiver mission_rx_;  // uploads from the companion
  Site site_;
  drivers::FlightMode mode_ = drivers::FlightMode::kLoiter;
  bool armed_ = true;  // the pilot armed it on the launch pad
  // ArduPilot's ap.auto_armed: AUTO takes off from the pad only after MISSION_START (or the
  // pilot's throttle); PX4's mission starts on the mode switch.
  bool auto_armed_ = false;
  bool gps_ok_ = true;
  Failsafe failsafe_ = Failsafe::kNone;
  bool ekf_failsafe_ = false;     // ArduPilot's failsafe.ekf
  bool status_critical_ = false;  // HEARTBEAT.system_status = MAV_STATE_CRITICAL
  bool attitude_silent_ = false;
  bool nan_attitude_pending_ = false;
  ForeignComponent foreign_;  // the other component (set_foreign_component)
  int64_t gps_lost_ns_ = -1;
  uint64_t mode_commands_ = 0;
  // Estimator.
  Eigen::Vector3d gps_error_{0.0, 0.0, 0.0};
  Eigen::Vector3d p_est_{0.0, 0.0, 0.0};
  Eigen::Vector3d v_est_{0.0, 0.0, 0.0};
  bool estimate_init_ = false;
  // Hold target.
  Eigen::Vector3d hold_target_{0.0, 0.0, 0.0};
  double hold_yaw_ = 0.0;
  bool hold_init_ = false;
  // Mission.
  std::vector<Eigen::Vector3d> mission_;
  double mission_speed_ = 5.0;
  std::vector<double> leg_yaw_;
  std::size_t leg_ = 0;
  bool taking_off_ = true;
  int64_t takeoff_start_ns_ = -1;  // when the take-off began climbing
  bool mission_done_ = false;
  uint16_t mission_items_ = 0;  // of the last upload
  int64_t next_mission_current_ns_ = 0;
  // Offboard.
  drivers::AttitudeSetpoint setpoint_;
  double setpoint_thrust_ = 0.5;
  double climb_target_ = 0.0;  // ArduPilot: the shaped climb rate (PILOT_ACCEL_Z)
  int64_t last_offboard_ns_ = -1;
  int64_t setpoint_ns_ = -1;
  // Telemetry schedule.
  int64_t next_heartbeat_ns_ = 0, next_attitude_ns_ = 0, next_position_ns_ = 0, next_gps_ns_ = 0,
          next_sys_ns_ = 0, next_hud_ns_ = 0;
  int64_t boot_ns_ = -1;
  std::vector<uint8_t> pending_out_;  // acknowledgements, sent with the next telemetry
  // Per drivers::TelemetryStream: the interval it is streamed at, 0: not streamed.
  std::array<int64_t, drivers::kTelemetryStreamCount> stream_interval_ns_{};
  uint8_t set_message_interval(uint32_t msgid, float interval_us);
  void request_data_stream(uint8_t stream_id, uint16_t rate_hz, bool start);
  bool stream_due(drivers::TelemetryStream stream, int64_t now_ns, int64_t& next_ns) const;
  std::vector<AutopilotEvent> events_;
};

}  // namespace homeward::hil
