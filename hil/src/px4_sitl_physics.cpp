#include "homeward/hil/px4_sitl_physics.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "homeward/hil/free_instance.hpp"
#include "homeward/hil/px4_airframe.hpp"

namespace homeward::hil {

namespace {

namespace mav = drivers::mavlink;

constexpr uint8_t kModeFlagSafetyArmed = 128;  // MAV_MODE_FLAG_SAFETY_ARMED

RotorLayout rotors_of(const std::string& binary, const std::string& model) {
  const std::string file = px4_airframe_file(px4_romfs_of(binary), model);
  if (file.empty()) {
    throw std::runtime_error("PX4 airframe '" + model + "' not found in " + px4_romfs_of(binary) +
                             "/init.d-posix/airframes");
  }
  return px4_rotor_layout(read_px4_airframe_defaults(file));
}

std::string binary_of(const Px4SitlConfig& config) {
  const std::string binary = find_px4_sitl(config);
  if (binary.empty()) {
    throw std::runtime_error(
        "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place it at "
        "../shared/tools/px4-sitl/bin/px4 beside the source tree, its etc/ beside bin/)");
  }
  return binary;
}

// PX4's rcS runs its client commands (px4-param, px4-commander, ...) from the folder of the
// binary it was started as, where each is a symlink to px4. A copy that did not keep symlinks
// (the shared folder's: each is a 3-byte file saying "px4") cannot run them ("px4-param:
// Permission denied"), so the bench starts PX4 from a bin/ of its own in the working directory,
// every entry a symlink: px4 to the binary, each client to px4, the rest to the originals.
std::string private_bin(const std::string& binary, const std::string& work_dir) {
  namespace fs = std::filesystem;
  const fs::path bin = fs::path(work_dir) / "bin";
  fs::create_directories(bin);
  for (const auto& entry : fs::directory_iterator(fs::path(binary).parent_path())) {
    const fs::path link = bin / entry.path().filename();
    std::error_code ec;
    fs::remove(link, ec);
    const std::string name = entry.path().filename().string();
    std::string content;
    if (entry.is_regular_file() && entry.file_size() <= 8) {
      std::ifstream(entry.path()) >> content;
    }
    if (name == "px4") {
      fs::create_symlink(binary, link);
    } else if (entry.is_symlink() || content == "px4") {
      fs::create_symlink("px4", link);
    } else {
      fs::create_symlink(entry.path(), link);
    }
  }
  return (bin / "px4").string();
}

// rcS sources px4-rc.params from PATH after the airframe's defaults ("user defined params for
// instances can be in PATH"), and px4 puts the folder it was started from first in PATH: the
// bench's parameters go there, `param set` lines that override the airframe's and rcS's.
void write_rc_params(const std::string& bin, const std::vector<Px4Parameter>& parameters) {
  const std::string path = bin + "/px4-rc.params";
  std::ofstream f(path);
  f << "#!/bin/sh\n# Written by the bench for this run: config/px4/homeward.params, the "
       "scenario's\n# bench.autopilot.params and the bench's wiring.\n";
  for (const auto& p : parameters) {
    char value[32];
    std::snprintf(value, sizeof(value), "%.9g", p.value);  // an integer parameter gets "4"
    f << "param set " << p.name << " " << value << "\n";
  }
  if (!f) {
    throw std::runtime_error("cannot write " + path);
  }
}

// rcS sources px4-rc.mavlink from PATH the same way ("user defined mavlink streams for
// instances can be in PATH"). With a companion on a serial line the bench's copy starts PX4's
// own links, then one more instance on that line, as a flight controller's TELEM2 has it
// (`mavlink start -d DEVICE -b BAUD -m onboard`), sending at most 46 kB/s: half of what 921600
// baud carries (8N1), a UART's margin.
void write_rc_mavlink(const std::string& bin, const std::string& device) {
  const std::string path = bin + "/px4-rc.mavlink";
  std::ofstream f(path);
  f << "#!/bin/sh\n# Written by the bench for this run: PX4's links";
  f << (device.empty() ? ".\n" : ", then the companion's serial line.\n");
  f << ". etc/init.d-posix/px4-rc.mavlink\n";
  if (!device.empty()) {
    f << "mavlink start -d " << device << " -b 921600 -m onboard -r 46080\n";
  }
  if (!f) {
    throw std::runtime_error("cannot write " + path);
  }
}

}  // namespace

Px4SitlPhysics::Px4SitlPhysics(const Px4SitlConfig& config, const VehicleConfig& vehicle,
                               const Site& site, const std::string& work_dir,
                               const std::vector<Px4Parameter>& parameters,
                               const std::string& companion_device)
    : config_(config),
      site_(site),
      work_dir_(work_dir),
      log_(work_dir + "/px4.log"),
      frame_(config.frame, vehicle.mass_kg, rotors_of(binary_of(config), config.model)) {
  const std::string binary = binary_of(config);
  std::filesystem::create_directories(work_dir);
  // PX4 keeps its parameters and its mission store in the working directory across runs; a
  // run starts from the airframe's defaults and the bench's parameters alone, as ArduPilot's
  // --wipe does (its ULogs in log/ stay).
  for (const char* state : {"parameters.bson", "parameters_backup.bson", "dataman"}) {
    std::error_code ec;
    std::filesystem::remove(std::filesystem::path(work_dir) / state, ec);
  }
  instance_ = claim_free_instance(config.instance, [this](int instance) {
    link_ = std::make_unique<Px4SimulatorLink>(4560 + instance);
  });
  const std::string px4 = private_bin(binary, work_dir);
  write_rc_params(std::filesystem::path(px4).parent_path().string(), parameters);
  write_rc_mavlink(std::filesystem::path(px4).parent_path().string(), companion_device);
  process_ = std::make_unique<ChildProcess>(
      std::vector<std::string>{px4, "-d", "-i", std::to_string(instance_), "-w", work_dir,
                               px4_romfs_of(binary)},
      log_, work_dir, std::vector<std::string>{"PX4_SIM_MODEL=" + config.model});
  const auto give_up =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(config.step_timeout_s);
  while (!link_->accept(100)) {
    if (!process_->running()) {
      throw std::runtime_error("PX4 SITL exited with status " +
                               std::to_string(process_->exit_code()) + " (see " + log_ + ")");
    }
    if (std::chrono::steady_clock::now() > give_up) {
      throw std::runtime_error("PX4 SITL never connected to the simulator link on port " +
                               std::to_string(4560 + instance_) + " (see " + log_ + ")");
    }
  }
}

Px4SitlPhysics::~Px4SitlPhysics() {
  if (process_) {
    process_->stop(2'000'000'000);
  }
}

void Px4SitlPhysics::add_noise(mav::HilSensor& s) {
  std::normal_distribution<float> accel(0.0f, 0.02f), gyro(0.0f, 0.002f), mag(0.0f, 0.002f),
      baro(0.0f, 0.01f);
  for (float* a : {&s.xacc, &s.yacc, &s.zacc}) {
    *a += accel(noise_);
  }
  for (float* g : {&s.xgyro, &s.ygyro, &s.zgyro}) {
    *g += gyro(noise_);
  }
  for (float* m : {&s.xmag, &s.ymag, &s.zmag}) {
    *m += mag(noise_);
  }
  s.abs_pressure += baro(noise_);
}

// In lockstep, no faster than real_time_factor: the step's simulated time is due on the wall
// clock no earlier than that many times less after the lockstep began.
void Px4SitlPhysics::pace() const {
  if (!lockstep_ || config_.real_time_factor <= 0.0) {
    return;
  }
  const double due_s = (steps_ - lockstep_step_) * kStepS / config_.real_time_factor;
  std::this_thread::sleep_until(lockstep_wall_ +
                                std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(due_s)));
}

void Px4SitlPhysics::step(VehicleModel& vehicle) {
  const uint64_t t_us = (steps_ + 1) * static_cast<uint64_t>(kStepS * 1e6);
  mav::HilSensor sensor =
      hil_sensor_of(vehicle.truth(), vehicle.specific_force_flu(), site_, field_, t_us);
  add_noise(sensor);
  link_->send(sensor);
  if (steps_ % kGpsEverySteps == 0) {
    link_->send(hil_gps_of(vehicle.truth(), site_, gps_, t_us));
  }
  // Booting, PX4 answers nothing: step at the wall clock's pace. In lockstep, wait for the
  // answer to this very step.
  const int wait_ms =
      lockstep_ ? static_cast<int>(config_.step_timeout_s * 1000) : static_cast<int>(kStepS * 1e3);
  pace();
  mav::HilActuatorControls a;
  if (link_->receive_actuators(a, wait_ms)) {
    if (!lockstep_ && (a.flags & mav::HilActuatorControls::kFlagLockstep) != 0) {
      lockstep_wall_ = std::chrono::steady_clock::now();
      lockstep_step_ = steps_;
    }
    lockstep_ = (a.flags & mav::HilActuatorControls::kFlagLockstep) != 0;
    armed_ = (a.mode & kModeFlagSafetyArmed) != 0;
    for (std::size_t i = 0; i < 4; ++i) {
      commands_[i] = a.controls[i];
    }
  } else if (lockstep_) {
    throw std::runtime_error("PX4 SITL sent no actuator controls for " +
                             std::to_string(config_.step_timeout_s) + " s (see " + log_ + ")");
  }
  const QuadWrench w = frame_.step(commands_, kStepS);
  vehicle.step_rigid(w, frame_.inertia(), frame_.angular_damping(), kStepS);
  ++steps_;
}

}  // namespace homeward::hil
