#include "homeward/hil/loop_script.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/common/realtime_thread.hpp"
#include "homeward/drivers/can/can_transport.hpp"
#include "homeward/drivers/can/userspace_can_bus.hpp"
#include "homeward/drivers/serial/serial_port.hpp"
#include "homeward/hil/gimbal_model.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/hil/sim_gimbal.hpp"
#include "homeward/hil/vehicle_model.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"

namespace homeward::hil {
namespace {

constexpr int64_t kStepNs = 2 * kNsPerMs;           // the world at 500 Hz
constexpr int64_t kSnapshotNs = kNsPerSecond / 15;  // perception's rate
constexpr int64_t kHeartbeatNs = kNsPerSecond / 2;  // the operator's link
constexpr uint32_t kTrunkId = 1000;

// What perception publishes in each part of the round.
enum class Perception { kLearn, kReturn, kSilent, kNan, kJump, kWeak, kHome };

Perception perception_at(double t, bool odd_round) {
  if (t < 2.2) {
    return Perception::kLearn;
  }
  if (t >= 5.0 && t < 6.0) {
    return Perception::kSilent;
  }
  // A bad snapshot is dropped and does not feed the watchdog: HOLD only once they have gone
  // on for longer than snapshot_hold_s, with their own cause.
  if (t >= 8.0 && t < 9.0) {
    return Perception::kNan;
  }
  if (t >= 10.0 && t < 11.0) {
    return Perception::kJump;
  }
  if (t >= 12.0 && t < 13.5) {
    return Perception::kWeak;
  }
  if (t >= 15.0) {
    return odd_round && t >= 17.0 && t < 20.0 ? Perception::kSilent : Perception::kHome;
  }
  return Perception::kReturn;
}

const char* name(Perception p) {
  switch (p) {
    case Perception::kLearn:
      return "learn-phase snapshots";
    case Perception::kReturn:
      return "localized return snapshots";
    case Perception::kSilent:
      return "no snapshots";
    case Perception::kNan:
      return "snapshots with a NaN";
    case Perception::kJump:
      return "snapshots 6 m off";
    case Perception::kWeak:
      return "snapshots with 5 inliers";
    case Perception::kHome:
      return "snapshots at the route's start";
  }
  return "?";
}

// A return snapshot: the leaf on a straight route along -x of the trunk vehicle frame, 0.5 m
// to its right, swaying slowly along it; the camera looking back (gimbal yaw pi).
void fill_snapshot(Perception p, int64_t now, uint64_t sequence, double t,
                   ipc::LocalizationSnapshot& s) {
  s = ipc::LocalizationSnapshot{};
  static const Transform T_sv = [] {
    GimbalJoints back;
    back.yaw = M_PI;
    return T_sensor_vehicle(CameraMount{}, back, 0.0, 0.0);
  }();
  const bool home = p == Perception::kHome;
  double along = 1.0 + 0.5 * std::sin(0.5 * t);
  if (p == Perception::kJump) {
    along += 6.0;
  }
  // Home: the leaf over the route's first vertex, as arrival (its distance plus the leaf's own
  // offset within arrival_radius_m) wants it.
  const Transform T_vtrunk_vleaf(
      Eigen::Matrix3d::Identity(),
      home ? Eigen::Vector3d(-0.3, -0.2, 0.1) : Eigen::Vector3d(-along, -0.5, 0.1));
  s.T_leaf_trunk = ipc::to_msg(T_sv * T_vtrunk_vleaf.inverse() * T_sv.inverse());
  s.T_sensor_vehicle_leaf = ipc::to_msg(T_sv);
  s.T_sensor_vehicle_trunk = ipc::to_msg(T_sv);
  if (p == Perception::kNan) {
    s.T_leaf_trunk.x = std::numeric_limits<double>::quiet_NaN();
  }
  s.sequence = sequence;
  s.image_t_ns = now;
  s.publish_t_ns = now;
  s.phase = p == Perception::kLearn ? ipc::Phase::kLearn : ipc::Phase::kReturn;
  s.localized = p != Perception::kLearn;
  s.placed = p != Perception::kLearn ? 1 : 0;
  s.vo_ok = true;
  s.localization_inliers = p == Perception::kWeak ? 5 : 90;
  s.covariance[0] = s.covariance[7] = s.covariance[14] = 0.02;
  s.trunk_vertex_id = kTrunkId;
  s.map_vertex_count = 120;
  s.window_count = home ? 1 : 8;
  for (uint32_t i = 0; i < s.window_count; ++i) {
    s.window[i].id = kTrunkId - 1 - i;
    s.window[i].T_trunk_vertex = ipc::to_msg(
        T_sv * Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-5.0 * (i + 1), 0, 0)) *
        T_sv.inverse());
  }
  s.distance_to_start_m = home ? 0.2 : 60.0;
}

}  // namespace

// The script's devices and channels: everything its thread touches.
class LoopScript::World {
 public:
  explicit World(const LoopScriptOptions& options)
      : pty_(drivers::open_pseudo_terminal()),
        hub_(options.can_path),
        vehicle_(VehicleConfig{}, WindConfig{}, 7),
        autopilot_(SimAutopilotConfig{}, VehicleConfig{}, 7),
        gimbal_model_(GimbalModelConfig{}),
        gimbal_(gimbal_model_),
        snapshots_(ipc::topics::kLocalizationSnapshot),
        commands_(ipc::topics::kOperatorCommand) {
    fcntl(pty_.master_fd, F_SETFL, fcntl(pty_.master_fd, F_GETFL) | O_NONBLOCK);
    can_ = drivers::open_can_transport("ucan:" + options.can_path);
  }
  ~World() { drivers::close_pseudo_terminal(pty_); }

  const std::string& device() const { return pty_.slave_path; }

  /// One 2 ms step of the devices: physics, MAVLink both ways, DroneCAN both ways.
  void step_devices(int64_t now) {
    const double dt = ns_to_seconds(kStepNs);
    autopilot_.step(now, dt, vehicle_);
    const auto& truth = vehicle_.truth();
    gimbal_model_.step(ns_to_seconds(now), dt, truth.roll, truth.pitch, truth.yaw);
    for (ssize_t n; (n = ::read(pty_.master_fd, in_, sizeof(in_))) > 0;) {
      autopilot_.receive(in_, static_cast<std::size_t>(n), now);
    }
    out_.clear();
    autopilot_.transmit(now, truth, out_);
    if (!out_.empty() && ::write(pty_.master_fd, out_.data(), out_.size()) < 0) {
      ++pty_write_errors_;  // the driver has not opened the slave yet: the bytes are lost
    }
    can_out_.clear();
    gimbal_.transmit(now, can_out_);
    for (const auto& f : can_out_) {
      can_->send(f);
    }
    can_frame f;
    while (can_->receive(f, 0) > 0) {
      gimbal_.receive(f, now);
    }
  }

  void set_gps(bool ok, int64_t now) { autopilot_.set_gps_available(ok, now); }
  void pilot_takes_over(int64_t now) {
    autopilot_.pilot_mode_switch(SimAutopilot::kPilotMode, now);
  }
  void command(ipc::CommandType type, int64_t now) {
    ipc::OperatorCommand c;
    c.type = type;
    c.source = 2;  // a test
    c.sequence = ++command_sequence_;
    c.t_ns = now;
    commands_.publish_copy(c);
  }
  void snapshot(Perception p, int64_t now, double t) {
    snapshots_.publish(
        [&](ipc::LocalizationSnapshot& s) { fill_snapshot(p, now, snapshot_sequence_++, t, s); });
  }

 private:
  drivers::PseudoTerminal pty_;
  drivers::UserspaceCanHub hub_;
  std::unique_ptr<drivers::CanTransport> can_;
  VehicleModel vehicle_;
  SimAutopilot autopilot_;
  GimbalModel gimbal_model_;
  SimGimbal gimbal_;
  ipc::Publisher<ipc::LocalizationSnapshot> snapshots_;
  ipc::Publisher<ipc::OperatorCommand> commands_;
  uint8_t in_[4096];
  std::vector<uint8_t> out_;
  std::vector<can_frame> can_out_;
  uint64_t pty_write_errors_ = 0;
  uint32_t command_sequence_ = 0;
  uint64_t snapshot_sequence_ = 0;
};

LoopScript::LoopScript(const LoopScriptOptions& options)
    : options_(options), world_(std::make_unique<World>(options)) {}

LoopScript::~LoopScript() { stop(); }

const std::string& LoopScript::autopilot_device() const { return world_->device(); }
std::string LoopScript::gimbal_bus() const { return "ucan:" + options_.can_path; }

void LoopScript::start() {
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void LoopScript::stop() {
  stop_ = true;
  if (thread_.joinable()) {
    thread_.join();
  }
}

void LoopScript::run() {
  realtime_ = make_current_thread_realtime(options_.priority, options_.cpu).fifo;
  const int64_t round_ns = seconds_to_ns(options_.round_s);
  const int64_t start = monotonic_now_ns();
  int64_t round_start = start;
  uint64_t round = 0;
  double t_prev = -1.0;
  Perception playing = Perception::kSilent;
  int64_t next_snapshot = start, next_heartbeat = start;
  auto say = [&](const char* what) {
    if (options_.log_steps) {
      spdlog::info("loop script: round {}, t = {:.1f} s: {}", round,
                   ns_to_seconds(monotonic_now_ns() - round_start), what);
    }
  };
  rounds_ = 1;
  for (int64_t next = start; !stop_.load(); next += kStepNs) {
    const timespec ts{static_cast<time_t>(next / kNsPerSecond),
                      static_cast<long>(next % kNsPerSecond)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    const int64_t now = monotonic_now_ns();
    if (now - round_start >= round_ns) {
      round_start += round_ns;
      ++round;
      rounds_ = round + 1;
      t_prev = -1.0;
    }
    const double t = ns_to_seconds(now - round_start);
    auto crossed = [&](double at) { return t_prev < at && t >= at; };
    const bool odd = round % 2 == 1;
    if (crossed(0.0)) {
      world_->set_gps(true, now);
      say("GPS restored");
    }
    if (crossed(0.5)) {
      world_->command(ipc::CommandType::kLearn, now);
      say("operator: LEARN");
    }
    if (crossed(2.0)) {
      world_->set_gps(false, now);
      say("GPS lost");
    }
    if (!odd && crossed(17.0)) {
      world_->pilot_takes_over(now);
      say("the pilot's RC mode switch");
    }
    const Perception p = perception_at(t, odd);
    if (p != playing) {
      playing = p;
      say(name(p));
    }
    if (now >= next_snapshot) {
      next_snapshot += kSnapshotNs;
      if (p != Perception::kSilent) {
        world_->snapshot(p, now, t);
      }
    }
    if (now >= next_heartbeat) {
      next_heartbeat += kHeartbeatNs;
      world_->command(ipc::CommandType::kNone, now);
    }
    world_->step_devices(now);
    t_prev = t;
  }
}

}  // namespace homeward::hil
