#pragma once
// ArduPilot's own firmware as the bench's autopilot: ArduCopter SITL (the flight code of a
// real flight controller, built for Linux) in lockstep with the bench's physics through its
// JSON interface (sitl_json.hpp). The bench stays the truth of the world: its wind, its
// airframe (a motor-level X quad, quad_frame.hpp, flown by SITL's PWM outputs), its gimbal and
// its renderer; SITL's clock advances only when the bench answers a step, so a run is as
// repeatable as SITL's own sensor noise allows and runs as fast as both can go.
//
// Wiring, as on a vehicle: homeward's MAVLink goes to SITL's SERIAL1 (a companion on TELEM2:
// TCP 5762 + 10 N in lockstep, a pseudo-terminal on the wall clock, sitl_companion_port.hpp); the
// bench plays the pilot and the ground station on SERIAL0 (TCP 5760
// + 10 N): it arms the vehicle on the pad once the pre-arm checks pass, flips the "RC mode
// switch" (a mode change from the pilot's side), and fails the GPS with SIM_GPS_DISABLE 1. It
// reads the firmware's own account of the flight from that port: HEARTBEAT mode changes,
// STATUSTEXT, MISSION_ITEM_REACHED.
//
// Parameters: copter.parm and airsim-quadX.parm beside the binary (ArduPilot's own SITL
// defaults), config/ardupilot/homeward.parm (what a user sets on a real vehicle for
// homeward), and a bench.parm written per run (the scenario's firmware parameters and
// SIM_RATE_HZ).
//
// On the wall clock (homeward-hil, BenchClock::kWallClock) the same exchange runs at SITL's
// real-time rate (`--speedup 1`): the bench answers each step as its 500 Hz physics tick comes
// due, so SITL's clock is the wall clock as long as both keep up (a late tick is counted by the
// bench as a physics overrun).

#include <memory>
#include <string>
#include <vector>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/status_text_assembler.hpp"
#include "homeward/drivers/serial/serial_port.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/hil/autopilot_backend.hpp"
#include "homeward/hil/child_process.hpp"
#include "homeward/hil/link_faults.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/quad_frame.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/hil/sitl_companion_port.hpp"
#include "homeward/hil/sitl_json.hpp"

namespace homeward::hil {

/// config/ardupilot/homeward.parm of the source tree (or an installed share/ folder).
std::string homeward_parm_path();
/// The value a SITL run gives the firmware for `name`: the scenario's (bench.autopilot.params)
/// where it set one, else config/ardupilot/homeward.parm's, else `fallback` (the firmware's
/// default).
double sitl_parameter(const FirmwareParams& params, const std::string& name, double given,
                      double fallback);

class ArduPilotSitl : public AutopilotBackend {
 public:
  /// Starts SITL in work_dir (its eeprom.bin and logs), connects the pilot's port and the
  /// companion's port. Throws std::runtime_error naming what failed (binary missing, SITL
  /// exited, a port that never opened).
  ArduPilotSitl(const SimAutopilotConfig& config, const VehicleConfig& vehicle, const Site& site,
                const std::string& work_dir, BenchClock clock = BenchClock::kLockstep);
  ~ArduPilotSitl() override;

  void step(int64_t now_ns, double dt_s, VehicleModel& vehicle) override;
  void receive(const uint8_t* data, std::size_t n, int64_t now_ns) override;
  void transmit(int64_t now_ns, const VehicleTruth& truth, std::vector<uint8_t>& out) override;

  void set_gps_available(bool available, int64_t now_ns) override;
  bool gps_available() const override { return gps_ok_; }
  bool pilot_mode_switch(drivers::FlightMode mode, int64_t now_ns) override;
  void failsafe_land(int64_t now_ns, const std::string& why) override;
  /// The firmware's own ATTITUDE stream on the companion's port stopped (and restarted) by
  /// MAV_CMD_SET_MESSAGE_INTERVAL on that very port: GCS_MAVLINK applies it per channel.
  void set_attitude_silent(bool silent) override;
  /// The bench plays the link: one ATTITUDE with a NaN yaw in among the firmware's, and another
  /// component's (MAV_COMP_ID_GIMBAL) HEARTBEATs, go to the companion.
  void send_nan_attitude() override { link_faults_.send_nan_attitude(); }
  void set_foreign_component(bool on) override { link_faults_.set_foreign_component(on); }

  drivers::FlightMode mode() const override { return mode_; }
  bool armed() const override { return armed_; }
  bool mission_complete() const override { return mission_done_; }
  bool in_failsafe() const override { return mode_ == drivers::FlightMode::kLand; }
  uint64_t mode_commands() const override { return mode_commands_; }
  double offboard_loss_timeout_s() const override { return config_.params.guid_timeout_s; }
  const std::vector<AutopilotEvent>& events() const override { return events_; }
  const char* backend() const override { return "sitl"; }

  /// Simulated seconds SITL has run, and physics steps answered.
  uint64_t steps() const { return steps_; }
  int instance() const { return instance_; }

 private:
  void write_bench_parm(const std::string& path) const;
  void exchange_one(VehicleModel& vehicle, double dt_s);
  void pilot_io(int64_t now_ns);
  void on_pilot_frame(const drivers::mavlink::Frame& f, int64_t now_ns);
  void watch_companion(const uint8_t* data, std::size_t n, int64_t now_ns);
  void watch_guided_timeout(int64_t now_ns);
  void on_item_reached(int seq, int64_t now_ns);
  template <class M>
  void pilot_send(const M& m);
  void pilot_command(uint16_t command, float p1, float p2);
  void event(int64_t now_ns, const std::string& text, bool failsafe);

  SimAutopilotConfig config_;
  int instance_ = 0;
  std::string work_dir_;
  std::unique_ptr<ChildProcess> process_;
  std::unique_ptr<drivers::UdpSocket> physics_;
  std::unique_ptr<drivers::SerialPort> pilot_;         // SERIAL0
  std::unique_ptr<SitlCompanionPort> companion_;       // SERIAL1
  drivers::mavlink::Encoder pilot_encoder_{255, 190};  // a ground station's ids
  drivers::mavlink::Parser pilot_parser_;
  drivers::mavlink::StatusTextAssembler pilot_texts_;  // the firmware's STATUSTEXT on that link
  drivers::mavlink::Parser companion_parser_;          // watches homeward's bytes on the way in
  QuadFrame frame_;
  SitlState last_state_;
  uint32_t last_frame_count_ = 0;
  bool have_frame_ = false;
  uint64_t steps_ = 0;
  int64_t first_step_ns_ = -1;
  double sim_time_s_ = 0.0;
  double step_debt_s_ = 0.0;  // bench time not yet covered by SITL steps
  // What the firmware reported on the pilot's port.
  drivers::FlightMode mode_ = drivers::FlightMode::kUnknown;
  uint32_t custom_mode_ = 0xFFFFFFFF;
  bool armed_ = false;
  bool gps_ok_ = true;
  bool mission_done_ = false;
  int mission_count_ = -1;  // items of the last upload that passed through
  int64_t next_arm_ns_ = 0;
  int64_t next_heartbeat_ns_ = 0;
  uint64_t mode_commands_ = 0;
  int64_t last_target_ns_ = -1;  // the companion's last SET_ATTITUDE_TARGET
  bool levelled_ = false;        // GUID_TIMEOUT has replaced the target
  std::string last_prearm_;
  std::vector<AutopilotEvent> events_;
  LinkFaults link_faults_;
};

}  // namespace homeward::hil
