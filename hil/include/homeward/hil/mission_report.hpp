#pragma once
// What a mission run records and what it concludes: per control tick and per keyframe samples
// with ground truth, the transitions and faults, and the report's figures (report.json), the
// trajectory file (trajectory.csv) and the paper's plots.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "homeward/hil/scenario.hpp"

namespace homeward::hil {

struct TickSample {
  double t_s = 0.0;
  Eigen::Vector3d p{0.0, 0.0, 0.0};  // true position, ENU
  double roll = 0.0, pitch = 0.0, yaw = 0.0;
  Eigen::Matrix3d C_world_sensor = Eigen::Matrix3d::Identity();  // true camera attitude
  // Perception's estimate as control used it: the leaf in the trunk frame.
  uint64_t trunk = 0;
  Eigen::Vector3d p_leaf_in_trunk{0.0, 0.0, 0.0};
  Eigen::Vector4d q_leaf_trunk{1.0, 0.0, 0.0, 0.0};  // w, x, y, z of C_leaf_trunk
  bool localized = false;
  double cmd_roll = 0.0, cmd_pitch = 0.0, cmd_yaw_rate = 0.0, cmd_climb = 0.0;
  double gimbal_roll = 0.0, gimbal_pitch = 0.0, gimbal_yaw = 0.0;
  double cross_track_estimated_m = 0.0;
  uint8_t speed_limit = 0;  // control::SpeedLimit: what set the reference speed
  std::string state;
  bool returning = false;  // on the way home (control's RETURN, or the GPS-flown return)
  std::string autopilot_mode;
  double snapshot_age_ms = -1.0;
};

struct KeyframeSample {
  double t_s = 0.0;
  Eigen::Vector3d p{0.0, 0.0, 0.0};
  bool localized = false;
  int inliers = 0;
  double camera_error_deg = 0.0;   // true camera attitude against the taught one nearby
  double vehicle_error_deg = 0.0;  // vehicle heading against the taught heading nearby
};

struct TransitionRecord {
  double t_s = 0.0;
  std::string from, to, cause;
};

struct FaultRecord {
  std::string type;
  double at_s = -1.0;  // when it began, on the bench's clock; < 0: it never began
  std::string expected;
  std::string observed;             // continue | hold_recover | hold | manual | autopilot_failsafe
  double detected_after_ms = -1.0;  // < 0: not detected
  double acted_after_ms = -1.0;     // < 0: no action
  std::string action = "none";      // the state (or autopilot failsafe) it led to
  bool map_intact = true;
  // The stored map's route (its privileged chain) over the path flown in LEARN; < 0: unknown.
  // A map cut short (perception stopped mapping on a return that control denied) is below 1.
  double map_coverage = -1.0;
  std::string result;  // the run's
  bool pass = false;
  // After a pilot takeover or the autopilot's own failsafe: how soon control went MANUAL, and
  // how many mode switches the companion still sent the autopilot after the fault (must be 0).
  double manual_after_ms = -1.0;
  int mode_requests_after_takeover = -1;  // < 0: not a takeover fault
  // HOLD rows: from where HOLD began to where the vehicle stopped (or HOLD ended).
  double hold_drift_m = -1.0;
  double hold_speed_mps = -1.0;  // the vehicle's speed when HOLD began
  // Autopilot failsafe rows: from the failsafe to the end of the run (a levelled vehicle drifts).
  double failsafe_drift_m = -1.0;
};

struct Stats {
  double rms = 0.0, p95 = 0.0, max = 0.0, p50 = 0.0, p99 = 0.0, p10 = 0.0, median = 0.0;
  std::size_t count = 0;
};
Stats stats_of(std::vector<double> v);

struct MissionRecord {
  std::vector<TickSample> ticks;
  std::vector<Eigen::Vector3d> learned_path;  // true positions while LEARN
  std::vector<TickSample> learned_ticks;      // the same ticks, with attitudes
  std::vector<KeyframeSample> keyframes;      // return keyframes
  std::vector<TransitionRecord> transitions;
  std::vector<FaultRecord> faults;
  std::vector<std::string> autopilot_events;
  // The firmware's parameters as homeward read them at link-up ("WPNAV_SPEED_UP=250 ...", a
  // "?" for one that never came), and what refused the flight if one did.
  std::string firmware_parameters;
  std::string firmware_problem;
  std::vector<double> perception_frame_ms;
  // Perception's frame time over the hand-over, from the start of the return to 10 s after it
  // (the learn store's close, the map's hand-over, the placement search, the first checkpoints).
  std::vector<double> handover_frame_ms;
  std::vector<double> snapshot_age_ms;        // at control, during the return
  std::vector<double> capture_to_command_ms;  // per snapshot, at its first use
  // Perception's stages per frame (lockstep, where the runner sees inside perception).
  std::vector<double> stage_extraction_ms, stage_stereo_ms, stage_matching_ms, stage_estimation_ms,
      stage_localization_ms;
  // Real time only: control loop wake-up latency over the run (p50, p99, max), microseconds.
  std::optional<std::array<double, 3>> control_wakeup_us;
  // Real time only: the autopilot driver's command to wire (p50, p99, max), microseconds.
  std::optional<std::array<double, 3>> command_to_wire_us;
  // Real time only: whether the control loop got SCHED_FIFO and locked memory.
  std::optional<bool> control_rt_granted;
  int vo_frames = 0;
  int vo_failures = 0;
  std::optional<Eigen::Vector3d> home;  // the true position at the first keyframe of the map
  std::string result = "timeout";
  double home_error_m = -1.0;
  double home_error_horizontal_m = -1.0;
  double duration_s = 0.0;
  double wall_s = 0.0;
  std::string mode = "lockstep";
  // The ground link (lockstep: every operator command went over it).
  uint64_t ground_bytes_out = 0;
  uint64_t ground_commands = 0;
  uint64_t ground_rejected = 0;
};

struct CrossTrack {
  std::vector<double> station_m;  // along the learned path
  std::vector<double> error_m;
};
/// Distances of the return's positions from the learned path (shifted by the altitude offset),
/// perpendicular to it: the y-z error of the paper.
/// The vehicle's true horizontal speed while control flies RETURN.
Stats return_ground_speed(const MissionRecord& r);
/// Seconds of RETURN by what set the reference speed (control::SpeedLimit, by index).
std::array<double, 5> return_speed_limits_s(const MissionRecord& r);
/// From the first RETURN to the HOME_HOVER after it, seconds; < 0 where it never arrived.
double return_duration_s(const MissionRecord& r);
CrossTrack cross_track(const MissionRecord& r, double altitude_offset_m);

/// The return's cross-track split where the paper reports it separately: at the corners (within
/// corner_radius_m along the learned path of a waypoint where the route turns by more than 20
/// degrees) and along the straights between them.
struct CornerSplit {
  Stats corners;
  Stats straights;
};
CornerSplit split_at_corners(const CrossTrack& xt, const MissionRecord& r,
                             const std::vector<Eigen::Vector2d>& route,
                             double corner_radius_m = 10.0);

/// A return keyframe's sample: where it was, and the camera's and vehicle's orientation errors
/// against the taught pose nearest to it.
KeyframeSample keyframe_sample(const MissionRecord& r, double t_s, const Eigen::Vector3d& p,
                               double yaw, const Eigen::Matrix3d& C_world_sensor, bool localized,
                               int inliers);

/// The hover's mean position against home (shifted by the altitude offset) into r.
void set_home_error(MissionRecord& r, const std::vector<Eigen::Vector3d>& hover,
                    double altitude_offset_m);

/// The stretches of unlocalized return keyframes as a JSON array: from_t_s, to_t_s, keyframes,
/// and where each began (east_m, north_m).
std::string failed_stretches_json(const std::vector<KeyframeSample>& keyframes);

/// One fault's record as a JSON object.
std::string fault_json(const FaultRecord& f);

/// Writes report.json (returns its text), trajectory.csv and the plots into dir.
std::string write_report(const Scenario& scenario, const MissionRecord& r,
                         const std::vector<Container>& containers, const std::string& dir,
                         bool& pass);

}  // namespace homeward::hil
