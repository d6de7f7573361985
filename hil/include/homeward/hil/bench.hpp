#pragma once
// The simulated world the real software flies in: village, airframe, wind, gimbal, autopilot
// and camera, advanced together on one clock. Its faces to homeward are the protocols: MAVLink
// bytes to and from the autopilot, DroneCAN frames to and from the gimbal, and rendered stereo
// frames. The lockstep runner and homeward-hil (real time) both drive it.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/se3.hpp"
#include "homeward/hil/autopilot_backend.hpp"
#include "homeward/hil/gimbal_model.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/hil/sim_gimbal.hpp"
#include "homeward/hil/stereo_renderer.hpp"
#include "homeward/hil/vehicle_model.hpp"
#include "homeward/hil/world.hpp"
#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::hil {

class Bench {
 public:
  /// preload_mission: the autopilot starts with the scenario's route as its mission, as if a
  /// ground station had uploaded it before the bench started; otherwise the operator uploads
  /// route_mission() over the ground link and the mission protocol.
  /// work_dir: where a SITL autopilot (bench.autopilot.backend: sitl) keeps its files; clock:
  /// whether SITL follows the bench's steps as fast as they come or keeps the wall clock.
  Bench(const Scenario& scenario, const CameraMount& mount, bool preload_mission = true,
        const std::string& work_dir = "", BenchClock clock = BenchClock::kLockstep);
  /// The scenario's learn route as the waypoint mission the operator uploads.
  drivers::mission::Mission route_mission() const { return route_mission_; }

  /// Advances the physics by dt_s to now_ns: the autopilot's inner loops, the airframe, the
  /// gimbal.
  void step(int64_t now_ns, double dt_s);
  /// Renders the pair the camera sees now into frame (header, calibration and pixels).
  void render(int64_t now_ns, uint64_t sequence, ipc::StereoFrame& frame);
  /// The same from a pose taken earlier (real time: the camera thread renders while the physics
  /// runs on). Touches only the renderer.
  void render_from(const Transform& T_world_sensor, const Eigen::Vector3d& v_enu, int64_t now_ns,
                   uint64_t sequence, ipc::StereoFrame& frame);

  /// The left camera's true pose, and the level heading frame's (`vehicle`).
  Transform T_world_sensor() const;
  Transform T_world_vehicle() const;

  const World& world() const { return *world_; }
  /// Relights the scene (the return's light, where it differs from the learn's).
  void set_lighting(const Lighting& lighting) { world_->set_lighting(lighting); }
  VehicleModel& vehicle() { return vehicle_; }
  const VehicleModel& vehicle() const { return vehicle_; }
  GimbalModel& gimbal() { return gimbal_; }
  const GimbalModel& gimbal() const { return gimbal_; }
  AutopilotBackend& autopilot() { return *autopilot_; }
  SimGimbal& gimbal_node() { return gimbal_node_; }
  const CameraConfig& camera() const { return renderer_->config(); }
  void set_parallel_rendering(bool parallel) { renderer_->set_parallel(parallel); }

 private:
  std::unique_ptr<World> world_;
  CameraMount mount_;
  VehicleModel vehicle_;
  GimbalModel gimbal_;
  std::unique_ptr<AutopilotBackend> autopilot_;
  SimGimbal gimbal_node_;
  std::unique_ptr<StereoRenderer> renderer_;
  int64_t last_frame_ns_ = -1;
  drivers::mission::Mission route_mission_;
};

}  // namespace homeward::hil
