#pragma once
// PX4's own firmware flying the bench's airframe in lockstep: px4_sitl_default started in a
// working directory of its own (the shared folder is read-only), PX4_SIM_MODEL naming the
// airframe whose rotors the bench then places where PX4's allocator expects them
// (px4_airframe.hpp), and each sensor period (4 ms: 250 Hz, as PX4's simulator_mavlink is
// driven) one exchange on the simulator link: HIL_SENSOR of the vehicle now (and HIL_GPS every
// 100 ms), PX4's HIL_ACTUATOR_CONTROLS, its four motor commands flown for the step by the
// bench's motor-level quad (thrust linear in the command: PX4's THR_MDL_FAC 0; the hover
// command MPC_THR_HOVER's 0.5) under the bench's wind and drag.
//
// The sensors carry white noise (accelerometer 0.02 m/s^2, gyro 0.002 rad/s, magnetometer 0.002
// gauss, barometer 0.01 hPa, about 8 cm): PX4's DataValidator reports a value repeated exactly
// 100 times as STALE ("MAG #0 failed: STALE!") and the pre-flight checks then fail, as no real
// sensor repeats itself. The noise is seeded: a run repeats.
//
// While PX4 boots it answers nothing, and its clock is HIL_SENSOR's time: the bench steps at the
// wall clock's pace until the first answer with the lockstep flag, then waits for one answer per
// step, so that a run repeats as far as PX4's own threads allow.

#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "homeward/hil/child_process.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/px4_parameter_file.hpp"
#include "homeward/hil/px4_sensors.hpp"
#include "homeward/hil/px4_simulator_link.hpp"
#include "homeward/hil/px4_sitl_config.hpp"
#include "homeward/hil/quad_frame.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {

class Px4SitlPhysics {
 public:
  static constexpr double kStepS = 0.004;
  static constexpr int kGpsEverySteps = 25;  // 10 Hz

  /// Starts PX4 in work_dir (its parameters, dataman, ULog in work_dir/log) with `parameters`
  /// set over the airframe's defaults and, where companion_device names a serial device, one
  /// more onboard MAVLink instance on it. Throws std::runtime_error naming what failed (no
  /// binary, no airframe, PX4 never connected).
  Px4SitlPhysics(const Px4SitlConfig& config, const VehicleConfig& vehicle, const Site& site,
                 const std::string& work_dir, const std::vector<Px4Parameter>& parameters = {},
                 const std::string& companion_device = "");
  ~Px4SitlPhysics();

  /// One sensor period of PX4 and the vehicle.
  void step(VehicleModel& vehicle);
  /// The GPS fails (HIL_GPS with fix 0, as a receiver reports it) or comes back.
  void set_gps(bool available) { gps_ = available; }

  int instance() const { return instance_; }
  /// PX4's companion (offboard) MAVLink port on UDP: 14580 + instance. A companion sends there
  /// first: PX4 answers its first peer (px4-rc.mavlink's own remote port is 14540 + N only up
  /// to N = 9, 14549 for every instance above, so parallel runs would share it).
  int companion_port() const { return 14580 + instance_; }
  /// PX4's GCS MAVLink port on UDP: 18570 + instance (it sends to 14550 until a peer speaks).
  int gcs_port() const { return 18570 + instance_; }
  uint64_t steps() const { return steps_; }
  double sim_time_s() const { return steps_ * kStepS; }
  /// PX4 answers every step (its modules run).
  bool in_lockstep() const { return lockstep_; }
  /// HIL_ACTUATOR_CONTROLS' mode has MAV_MODE_FLAG_SAFETY_ARMED.
  bool armed() const { return armed_; }
  const std::string& log_path() const { return log_; }

 private:
  void add_noise(drivers::mavlink::HilSensor& sensor);
  void pace() const;

  Px4SitlConfig config_;
  Site site_;
  MagneticField field_;
  std::string work_dir_;
  std::string log_;
  int instance_ = 0;
  std::unique_ptr<Px4SimulatorLink> link_;
  std::unique_ptr<ChildProcess> process_;
  QuadFrame frame_;
  std::array<double, 4> commands_{};
  std::mt19937 noise_{20260615};
  uint64_t steps_ = 0;
  bool lockstep_ = false;
  std::chrono::steady_clock::time_point lockstep_wall_;  // when PX4 first answered in lockstep
  uint64_t lockstep_step_ = 0;
  bool armed_ = false;
  bool gps_ = true;
};

}  // namespace homeward::hil
