#pragma once
// PX4's own firmware as the bench's autopilot: px4_sitl_default flying the bench's airframe in
// lockstep (px4_sitl_physics.hpp), with homeward's MAVLink on PX4's onboard link and the bench
// playing the pilot and the ground station on PX4's GCS link, as ArduPilotSitl does for
// ArduPilot (ardupilot_sitl.hpp).
//
// Wiring, as PX4's SITL starts its MAVLink instances (etc/init.d-posix/px4-rc.mavlink):
// homeward's bytes go to the onboard (offboard API) instance on UDP 14580 + N, which answers
// its first peer, or (Px4SitlConfig::companion, the wall clock's default) to one more onboard
// instance on a pseudo-terminal that PX4 opens as a serial device, a flight controller's TELEM2;
// the bench's ground station talks to the GCS instance on UDP 18570 + N: it arms the vehicle on the
// pad once the pre-arm checks pass, flips the "RC mode switch" (a DO_SET_MODE from the pilot's
// side), and reads the firmware's own account of the flight from that link: HEARTBEAT mode changes,
// STATUSTEXT, MISSION_ITEM_REACHED. GPS fails when the bench sends HIL_GPS with fix 0.
//
// Parameters: the airframe's defaults, config/px4/homeward.params (what a user loads for
// homeward), the scenario's bench.autopilot.params in PX4's names, and the bench's wiring:
// MAV_SYS_ID 1 (rcS sets N + 1 per instance; homeward-control talks to system 1).

#include <memory>
#include <string>
#include <vector>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/status_text_assembler.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/hil/autopilot_backend.hpp"
#include "homeward/hil/link_faults.hpp"
#include "homeward/hil/px4_parameter_file.hpp"
#include "homeward/hil/px4_sitl_physics.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/hil/sitl_companion_port.hpp"

namespace homeward::hil {

/// The parameters a PX4 SITL run sets: homeward.params, then the scenario's, then the
/// bench's wiring.
std::vector<Px4Parameter> px4_sitl_parameters(const FirmwareParams& scenario);

class Px4Sitl : public AutopilotBackend {
 public:
  /// Starts PX4 in work_dir and opens both links. Throws std::runtime_error naming what failed.
  /// On the wall clock the bench's clock paces PX4 (real_time_factor is not applied).
  Px4Sitl(const SimAutopilotConfig& config, const VehicleConfig& vehicle, const Site& site,
          const std::string& work_dir, BenchClock clock = BenchClock::kLockstep);

  void step(int64_t now_ns, double dt_s, VehicleModel& vehicle) override;
  void receive(const uint8_t* data, std::size_t n, int64_t now_ns) override;
  void transmit(int64_t now_ns, const VehicleTruth& truth, std::vector<uint8_t>& out) override;

  void set_gps_available(bool available, int64_t now_ns) override;
  bool gps_available() const override { return gps_ok_; }
  bool pilot_mode_switch(drivers::FlightMode mode, int64_t now_ns) override;
  void failsafe_land(int64_t now_ns, const std::string& why) override;
  /// PX4's ATTITUDE stream on the onboard link stopped (and restarted) by
  /// MAV_CMD_SET_MESSAGE_INTERVAL on that link: each MAVLink instance keeps its own streams.
  void set_attitude_silent(bool silent) override;
  void send_nan_attitude() override { link_faults_.send_nan_attitude(); }
  void set_foreign_component(bool on) override { link_faults_.set_foreign_component(on); }

  drivers::FlightMode mode() const override { return mode_; }
  bool armed() const override { return armed_; }
  bool mission_complete() const override { return mission_done_; }
  bool in_failsafe() const override { return mode_ == drivers::FlightMode::kLand; }
  uint64_t mode_commands() const override { return mode_commands_; }
  double offboard_loss_timeout_s() const override { return of_loss_timeout_s_; }
  const std::vector<AutopilotEvent>& events() const override { return events_; }
  const char* backend() const override { return "sitl"; }

  const Px4SitlPhysics& physics() const { return *physics_; }

 private:
  void pilot_io(int64_t now_ns);
  void on_pilot_frame(const drivers::mavlink::Frame& f, int64_t now_ns);
  void on_heartbeat(uint32_t custom_mode, bool armed, int64_t now_ns);
  void watch_companion(const uint8_t* data, std::size_t n, int64_t now_ns);
  void watch_firmware(const uint8_t* data, std::size_t n, int64_t now_ns);
  void on_item_reached(int seq, int64_t now_ns);
  template <class M>
  void pilot_send(const M& m);
  void pilot_set_mode(drivers::FlightMode mode);
  void event(int64_t now_ns, const std::string& text, bool failsafe);
  void companion_send(const uint8_t* data, std::size_t n);
  std::size_t companion_receive(uint8_t* data, std::size_t n);

  double of_loss_timeout_s_ = 1.0;
  std::unique_ptr<Px4SitlPhysics> physics_;
  // homeward's end of its link to PX4: the serial line where there is one, else UDP.
  std::unique_ptr<SitlCompanionPort> serial_;
  drivers::UdpSocket companion_{"127.0.0.1:0"};
  drivers::UdpSocket pilot_{"127.0.0.1:0"};  // the ground station's
  drivers::mavlink::Encoder pilot_encoder_{255, 190};
  drivers::mavlink::Parser pilot_parser_;
  drivers::mavlink::StatusTextAssembler pilot_texts_;  // the firmware's STATUSTEXT on that link
  drivers::mavlink::Parser companion_parser_;          // watches homeward's bytes on the way in
  drivers::mavlink::Parser firmware_parser_;           // and PX4's answers on the way out
  double step_debt_s_ = 0.0;
  int64_t next_heartbeat_ns_ = 0;
  int64_t next_arm_ns_ = 0;
  int64_t next_sticks_ns_ = 0;  // the pilot's MANUAL_CONTROL, 20 Hz
  // What the firmware reported on the GCS link.
  drivers::FlightMode mode_ = drivers::FlightMode::kUnknown;
  uint32_t custom_mode_ = 0xFFFFFFFF;
  bool armed_ = false;
  bool flown_ = false;  // the mission started: the pilot does not arm again
  bool gps_ok_ = true;
  bool mission_done_ = false;
  int mission_count_ = -1;
  uint64_t mode_commands_ = 0;
  drivers::FlightMode asked_ = drivers::FlightMode::kUnknown;  // by the companion or the pilot
  std::vector<AutopilotEvent> events_;
  LinkFaults link_faults_;
};

}  // namespace homeward::hil
