#include "homeward/hil/bench.hpp"

#include <unistd.h>

#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "homeward/hil/ardupilot_sitl.hpp"
#include "homeward/hil/px4_sitl.hpp"
#include "homeward/ipc/stereo_camera_msg.hpp"

namespace homeward::hil {

namespace {

std::unique_ptr<AutopilotBackend> make_autopilot(const Scenario& sc, const std::string& work_dir,
                                                 BenchClock clock) {
  if (sc.autopilot.backend == "sitl") {
    const std::string dir =
        work_dir.empty() ? "/tmp/homeward-sitl-" + std::to_string(getpid()) : work_dir;
    if (sc.autopilot.profile == "px4") {
      return std::make_unique<Px4Sitl>(sc.autopilot, sc.vehicle, Site{}, dir, clock);
    }
    return std::make_unique<ArduPilotSitl>(sc.autopilot, sc.vehicle, Site{}, dir, clock);
  }
  return std::make_unique<SimAutopilot>(sc.autopilot, sc.vehicle, sc.seed);
}

}  // namespace

Bench::Bench(const Scenario& scenario, const CameraMount& mount, bool preload_mission,
             const std::string& work_dir, BenchClock clock)
    : world_(std::make_unique<World>(scenario.world, scenario.learn_lighting,
                                     scenario.world_seed_value(), scenario.route_with_home())),
      mount_(mount),
      vehicle_(scenario.vehicle, scenario.wind, scenario.seed),
      gimbal_(scenario.gimbal),
      autopilot_(make_autopilot(scenario, work_dir, clock)),
      gimbal_node_(gimbal_),
      renderer_(std::make_unique<StereoRenderer>(*world_, scenario.camera, scenario.seed)),
      route_mission_(mission_for_scenario(scenario)) {
  vehicle_.reset(Eigen::Vector3d::Zero(), 0.0);
  if (preload_mission) {
    auto* sim = dynamic_cast<SimAutopilot*>(autopilot_.get());
    if (sim == nullptr) {
      throw std::runtime_error("a SITL autopilot takes its mission over MAVLink only");
    }
    const FlightPlan plan =
        flight_plan(Site{}, route_mission_, scenario.autopilot.profile == "ardupilot");
    sim->set_mission(plan.waypoints, plan.speed_mps);
  }
}

void Bench::step(int64_t now_ns, double dt) {
  autopilot_->step(now_ns, dt, vehicle_);
  const auto& t = vehicle_.truth();
  gimbal_.step(ns_to_seconds(now_ns), dt, t.roll, t.pitch, t.yaw);
}

Transform Bench::T_world_vehicle() const {
  const auto& t = vehicle_.truth();
  return Transform(rotation_from_euler(0.0, 0.0, t.yaw), t.p_enu);
}

Transform Bench::T_world_sensor() const {
  const auto& t = vehicle_.truth();
  return T_world_vehicle() * T_sensor_vehicle(mount_, gimbal_.joints(), t.roll, t.pitch).inverse();
}

void Bench::render(int64_t now_ns, uint64_t sequence, ipc::StereoFrame& frame) {
  render_from(T_world_sensor(), vehicle_.truth().v_enu, now_ns, sequence, frame);
}

void Bench::render_from(const Transform& T0, const Eigen::Vector3d& v_enu, int64_t now_ns,
                        uint64_t sequence, ipc::StereoFrame& frame) {
  const CameraConfig& c = renderer_->config();
  const double dt = last_frame_ns_ < 0 ? 1.0 / c.rate_hz : ns_to_seconds(now_ns - last_frame_ns_);
  last_frame_ns_ = now_ns;
  frame.version = ipc::StereoFrame::kVersion;
  frame.width = static_cast<uint16_t>(c.width);
  frame.height = static_cast<uint16_t>(c.height);
  frame.sequence = sequence;
  frame.t_ns = now_ns;
  frame.calibration = ipc::to_msg(c.stereo_camera());
  // Motion blur over the exposure: the pose then, extrapolated by the velocity for the end.
  const Transform T1(T0.C(), T0.r() + v_enu * renderer_->blur_s());
  renderer_->render_pair(T0, T1, dt, frame.left, frame.right);
  frame.exposure_us = static_cast<uint16_t>(std::min(65535.0, 1e6 * renderer_->exposure_s()));
}

}  // namespace homeward::hil
