#pragma once
// The control loop against simulated inputs, as the process runs it: a feeder thread plays
// perception (snapshots along a straight route), the autopilot (telemetry, mode results) and
// the gimbal through the same wait-free channels; the RT loop reads them, steps ControlCore and
// writes its commands back. Shared by the allocation test and homeward-rtbench.

#include <atomic>
#include <cmath>
#include <thread>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/common/latest_value.hpp"
#include "homeward/common/spsc_ring.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/rt_loop.hpp"

namespace homeward::control {

class SimulatedInputs {
 public:
  LatestValue<ipc::LocalizationSnapshot> snapshots;
  LatestValue<drivers::AutopilotTelemetry> autopilot;
  LatestValue<drivers::GimbalState> gimbal;
  SpscRing<ipc::OperatorCommand, 16> commands;
  SpscRing<drivers::ModeRequest, 16> mode_requests;  // loop -> feeder
  SpscRing<drivers::ModeResult, 16> mode_results;    // feeder -> loop
  LatestValue<drivers::AttitudeSetpoint> setpoints;  // loop -> feeder
  LatestValue<drivers::GimbalCommand> gimbal_commands;

  void start() {
    ipc::OperatorCommand c;
    c.type = ipc::CommandType::kReturn;
    commands.try_push(c);
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) {
      thread_.join();
    }
  }
  ~SimulatedInputs() { stop(); }

 private:
  void run() {
    int64_t next = monotonic_now_ns();
    uint64_t seq = 0;
    double x = 0.0;  // leaf progress along the segment, metres
    const CameraMount mount;
    GimbalJoints back;
    back.yaw = M_PI;
    const Transform T_sv = T_sensor_vehicle(mount, back, 0.0, 0.0);
    while (!stop_.load()) {
      const int64_t now = monotonic_now_ns();
      drivers::AutopilotTelemetry t;
      t.t_ns = now;
      t.link_ok = true;
      t.gps_ok = false;
      t.last_heartbeat_ns = now;
      t.mode = drivers::FlightMode::kOffboard;
      autopilot.write(t);
      drivers::GimbalState g;
      g.t_ns = now;
      g.online = true;
      g.last_node_status_ns = now;
      g.last_status_ns = now;
      gimbal.write(g);
      drivers::ModeRequest r;
      while (mode_requests.try_pop(r)) {
        mode_results.try_push(drivers::ModeResult{r.id, r.mode, true, 0});
      }
      // A snapshot every 1/15 s: the leaf 0.5 m right of a straight route along -x, moving.
      ipc::LocalizationSnapshot s;
      x = std::fmod(x + 0.2, 4.0);
      const Transform T_vtrunk_vleaf(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-x, -0.5, 0.1));
      s.T_leaf_trunk = ipc::to_msg(T_sv * T_vtrunk_vleaf.inverse() * T_sv.inverse());
      s.T_sensor_vehicle_leaf = ipc::to_msg(T_sv);
      s.T_sensor_vehicle_trunk = ipc::to_msg(T_sv);
      s.sequence = seq++;
      s.image_t_ns = now;
      s.publish_t_ns = now;
      s.localized = true;
      s.vo_ok = true;
      s.localization_inliers = 90;
      s.covariance[0] = s.covariance[7] = s.covariance[14] = 0.02;
      s.trunk_vertex_id = 1000;
      for (uint32_t i = 0; i < 8; ++i) {
        s.window[i].id = 999 - i;
        s.window[i].T_trunk_vertex = ipc::to_msg(
            T_sv * Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-5.0 * (i + 1), 0, 0)) *
            T_sv.inverse());
      }
      s.window_count = 8;
      s.distance_to_start_m = 500.0;
      snapshots.write(s);
      next += kNsPerSecond / 15;
      timespec ts{static_cast<time_t>(next / kNsPerSecond), static_cast<long>(next % kNsPerSecond)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    }
  }
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// The loop body: what ControlProcess's loop does, with the simulated channels. Everything it
/// touches lives in this object, allocated before the first cycle.
class SimulatedLoopBody {
 public:
  SimulatedLoopBody(const ControlConfig& config, SimulatedInputs& inputs)
      : core_(config), inputs_(inputs) {}

  void operator()(int64_t now) {
    ControlInputs in;
    in.now_ns = now;
    in.snapshot_new = inputs_.snapshots.read(snapshot_);
    have_snapshot_ = have_snapshot_ || in.snapshot_new;
    in.snapshot = have_snapshot_ ? &snapshot_ : nullptr;
    std::size_t n = 0;
    while (n < commands_.size() && inputs_.commands.try_pop(commands_[n])) {
      ++n;
    }
    in.commands = commands_.data();
    in.command_count = n;
    in.operator_heard_ns = now;
    inputs_.autopilot.read(autopilot_);
    inputs_.gimbal.read(gimbal_);
    in.autopilot = &autopilot_;
    in.gimbal = &gimbal_;
    drivers::ModeResult result;
    in.mode_result = inputs_.mode_results.try_pop(result) ? &result : nullptr;
    core_.step(in, out_);
    if (out_.send_setpoint) {
      inputs_.setpoints.write(out_.setpoint);
    }
    if (out_.send_gimbal) {
      inputs_.gimbal_commands.write(out_.gimbal);
    }
    if (out_.request_mode) {
      inputs_.mode_requests.try_push(out_.mode);
    }
  }
  State state() const { return core_.state(); }

 private:
  ControlCore core_;
  SimulatedInputs& inputs_;
  ipc::LocalizationSnapshot snapshot_{};
  bool have_snapshot_ = false;
  std::array<ipc::OperatorCommand, 8> commands_{};
  drivers::AutopilotTelemetry autopilot_;
  drivers::GimbalState gimbal_;
  ControlOutputs out_;
};

}  // namespace homeward::control
