#pragma once
// A mission scenario (YAML): the route, the speeds, the weather, when GPS fails, the faults to
// inject and the criteria a run must meet. Unknown keys are errors, as everywhere in homeward.
//
//   name: suffield-loop
//   seed: 7
//   route: {altitude_m: 12, waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]}
//   learn: {speed_mps: 7}
//   return: {speed_mps: 3, altitude_offset_m: 0, control: visual}   # speed_mps: learn, the
//                                           # learn's own speed stretch by stretch
//   wind: {mean_mps: [2, 0, 0], gust_mps: 3}
//   gps_failure: {at: route_end}          # or {at_s: 60}
//   faults: [{type: camera_freeze, at_s: 120, duration_s: 2}]
//   pass: {cross_track_max_m: 1.5, cross_track_rms_m: 0.5, home_error_max_m: 2.0}
//   world: {kind: grassland, seed: 3}     # village (default) | grassland; seed: the scenario's
//   lighting: {learn: {sun_azimuth_deg: 135, sun_elevation_deg: 50, exposure_ev: 0},
//              return: {sun_azimuth_deg: 180}}  # the return's light; unset keys as the learn's
//   bench: {world: {...}, camera: {...}, vehicle: {...}, gimbal: {...}, autopilot: {...},
//           perception: threaded, perception_result_latency_frames: 2}

#include <Eigen/Core>
#include <string>
#include <vector>

#include "homeward/hil/gimbal_model.hpp"
#include "homeward/hil/sim_autopilot.hpp"
#include "homeward/hil/stereo_renderer.hpp"
#include "homeward/hil/vehicle_model.hpp"
#include "homeward/hil/world.hpp"

namespace homeward::hil {

struct FaultSpec {
  std::string type;  // see fault_injector.hpp for the kinds
  double at_s = 0.0;
  // What at_s counts from: start (the autopilot's mission start), learn (control's LEARN
  // begins: the map's first keyframe, after the autopilot's takeoff, which takes the simulated
  // autopilot 6 s less than ArduPilot's), return (the return's start), gps_loss (the bench's
  // GPS failure), bench (the bench's own start, on the pad).
  std::string after = "start";
  double duration_s = 0.0;
  double magnitude = 0.0;  // kind-specific (a jump in metres, a gust in m/s); 0: the default
  // What the system must do: continue | hold_recover | hold | manual | autopilot_failsafe, or
  // several separated by '|'.
  std::string expect = "continue";

  /// One of the five anchors above.
  static bool is_anchor(const std::string& after) {
    return after == "start" || after == "learn" || after == "return" || after == "gps_loss" ||
           after == "bench";
  }
};

struct PassCriteria {
  double cross_track_max_m = 3.6;
  double cross_track_rms_m = 1.5;
  double home_error_max_m = 2.0;
  double min_localization_rate = 0.0;  // of return keyframes localized
};

struct Scenario {
  std::string name = "unnamed";
  uint32_t seed = 7;
  double altitude_m = 12.0;
  std::vector<Eigen::Vector2d> waypoints;
  double learn_speed_mps = 7.0;
  double return_speed_mps = 3.0;
  bool return_speed_learned = false;  // return.speed_mps: learn
  double return_altitude_offset_m = 0.0;
  std::string return_control = "visual";  // visual | gps
  WindConfig wind;
  bool gps_failure_at_route_end = true;
  bool gps_never_fails = false;              // gps_failure: {at: none}
  bool return_command_at_route_end = false;  // operator: {return_at: route_end}
  double gps_failure_at_s = -1.0;
  std::vector<FaultSpec> faults;
  PassCriteria pass;
  double hover_s = 8.0;                 // hover at home this long before the run ends
  double timeout_s = 0.0;               // 0: from the route's length and the speeds
  double perception_latency_ms = 40.0;  // lockstep: when a snapshot reaches control
  // lockstep: perception's localization worker, loader and refinement inline on the frame's
  // thread, or on their own threads as in homeward-perception (each localization applied a
  // fixed number of frames after its keyframe, so that a run still repeats bit for bit).
  std::string perception = "inline";
  int perception_result_latency_frames = 2;
  WorldConfig world;
  int64_t world_seed = -1;  // world.seed; < 0: the scenario's seed
  Lighting learn_lighting;
  Lighting return_lighting;  // from the return's start (lockstep)
  CameraConfig camera;
  VehicleConfig vehicle;
  GimbalModelConfig gimbal;
  SimAutopilotConfig autopilot;

  double route_length_m() const;
  uint32_t world_seed_value() const;
  /// The waypoints with the launch point (0, 0) in front: where the village is built around.
  std::vector<Eigen::Vector2d> route_with_home() const;
  double effective_timeout_s() const;
  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

Scenario load_scenario(const std::string& path);

}  // namespace homeward::hil
