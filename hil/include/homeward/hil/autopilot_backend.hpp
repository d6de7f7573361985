#pragma once
// The bench's autopilot, whichever it is: the simulated one written here (sim_autopilot.hpp)
// or ArduPilot's own firmware in SITL (ardupilot_sitl.hpp). homeward sees only its MAVLink
// bytes; the bench also plays the pilot and the world around it (GPS that fails, an RC mode
// switch, the airframe its outputs fly).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "homeward/drivers/autopilot/autopilot_types.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {

/// Whose clock the bench runs on: lockstep (the bench's simulated time, as fast as the CPU
/// allows; the lockstep mission) or the wall clock (homeward-hil beside the deployed processes).
enum class BenchClock { kLockstep, kWallClock };

struct AutopilotEvent {
  int64_t t_ns = 0;
  std::string text;
  bool failsafe = false;
};

class AutopilotBackend {
 public:
  virtual ~AutopilotBackend() = default;

  /// Advances the autopilot and the airframe it flies by dt_s to now_ns.
  virtual void step(int64_t now_ns, double dt_s, VehicleModel& vehicle) = 0;
  /// Bytes from the companion computer (homeward-control's serial port).
  virtual void receive(const uint8_t* data, std::size_t n, int64_t now_ns) = 0;
  /// Bytes to the companion due at now_ns, appended to out.
  virtual void transmit(int64_t now_ns, const VehicleTruth& truth, std::vector<uint8_t>& out) = 0;

  /// The world's GPS: false is the scenario's GPS failure.
  virtual void set_gps_available(bool available, int64_t now_ns) = 0;
  virtual bool gps_available() const = 0;
  /// The pilot flips the RC mode switch. False when the firmware refuses the mode.
  virtual bool pilot_mode_switch(drivers::FlightMode mode, int64_t now_ns) = 0;
  /// The autopilot's own failsafe lands the vehicle (battery, RC loss).
  virtual void failsafe_land(int64_t now_ns, const std::string& why) = 0;
  /// Telemetry faults on the companion's port (fault_injector.hpp: attitude_stream_stop,
  /// telemetry_nan, foreign_heartbeat).
  virtual void set_attitude_silent(bool silent) = 0;
  virtual void send_nan_attitude() = 0;
  virtual void set_foreign_component(bool on) = 0;

  virtual drivers::FlightMode mode() const = 0;
  virtual bool armed() const = 0;
  virtual bool mission_complete() const = 0;
  virtual bool in_failsafe() const = 0;
  /// How many mode-switch commands the companion sent.
  virtual uint64_t mode_commands() const = 0;
  /// The offboard-loss timeout of the profile: GUID_TIMEOUT or COM_OF_LOSS_T.
  virtual double offboard_loss_timeout_s() const = 0;
  /// What the autopilot did, for the report: mode changes with their cause, failsafes.
  virtual const std::vector<AutopilotEvent>& events() const = 0;
  /// "sim" or "sitl", for the report.
  virtual const char* backend() const = 0;
};

}  // namespace homeward::hil
