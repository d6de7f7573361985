#pragma once
// Faults on cue, from the scenario's `faults` list, and what the system did about each.
//
// A fault starts at_s seconds after its anchor (`after`: the mission's start, the learn's, the
// return's, the GPS loss or the bench's start; see FaultSpec), and lasts duration_s. The first new
// safety flag, safety transition or autopilot failsafe after it starts is its detection; the first
// safety transition (HOLD, MANUAL) or autopilot failsafe is the action; what the run then did
// (continue, HOLD and recover, MANUAL, the autopilot's failsafe) is compared with `expect`.
//
// Kinds (the lockstep bench injects them into the same code the processes run):
//   perception_kill      perception dies; a new one (map from disk) starts after duration_s
//   perception_kill_learn  the same mid-route during learn (kill -9): the new process must
//                        go on with the map on disk, joined to it, and the return fly home
//   perception_stall     perception stops for duration_s, then goes on
//   snapshot_nan         snapshots carry NaN
//   snapshot_jump        T_leaf_trunk jumps sideways by magnitude metres (default 5)
//   snapshot_jump_behind the snapshot names a trunk two vertices behind (T_leaf_trunk and the
//                        window unchanged): the leaf placed a keyframe spacing or two back
//   snapshot_no_inliers  snapshots report zero localization inliers
//   camera_drop          no frames
//   camera_freeze        the last frame again and again (new timestamps, same pixels)
//   camera_black         all-black frames
//   serial_cut           the autopilot link drops every byte both ways (real time: the
//                        pseudo-terminal closed under homeward-control, as a pulled cable)
//   serial_garbage       noise bytes injected into both directions
//   serial_loss          half of the link's traffic lost
//   can_silent           the gimbal bus carries nothing either way
//   can_garbage          noise frames on the gimbal bus
//   gimbal_offline       the gimbal node stops publishing (NodeStatus and Status)
//   gimbal_status_stale  the gimbal's attitude Status stops, its NodeStatus goes on
//   operator_link_loss   the ground link goes silent
//   gps_loss_early       GPS fails at at_s, before the end of the route (the return starts there)
//   disk_full            map writes fail for duration_s during the learn phase
//   map_corrupt          a stored vertex record is damaged on disk at at_s
//   control_kill         control stops for good: the autopilot's own failsafe must take over
//   cpu_stress           stress-ng on every core (real time only)
//   wind_gust            an extra wind of magnitude m/s from the north (default 12)
//   pilot_takeover       the pilot flips the RC mode switch to the altitude mode (ALT_HOLD,
//                        ALTCTL) at at_s: homeward must go MANUAL and request no mode after
//   autopilot_failsafe_land  the autopilot lands by itself (its battery failsafe) at at_s
//   gps_return_mid_return    GPS comes back at at_s: homeward keeps flying by vision
//   ground_reflect       the operator goes silent and the companion's own ground frames come
//                        back to it (a looped radio): the operator watchdog must still fire
//   operator_hold        the operator holds at at_s and resumes after duration_s (HOLD's
//                        braking: hold_drift_m)
//   pilot_althold_after_gps_loss  the RC switch to the altitude mode (ALT_HOLD, ALTCTL) at_s
//                        after GPS fails in the learn (after: gps_loss): the pilot's, not the
//                        autopilot's failsafe: MANUAL, no mode request after
//   pilot_mode_while_offboard_pending  the same while homeward's offboard switch is in flight
//   pilot_stabilize_mid_return  STABILIZE (PX4 MANUAL) during the visual return
//   attitude_stream_stop ATTITUDE stops, HEARTBEAT goes on: MANUAL, "autopilot attitude lost"
//   telemetry_nan        one ATTITUDE with a NaN yaw: dropped and counted, the return goes on
//   foreign_heartbeat    component 154 on the vehicle's system id sends generic HEARTBEATs
//                        (custom_mode 0, which decodes as STABILIZE): ignored, home
//   return_without_map   the operator's return on the pad (after: bench): denied
//   return_denied_in_learn  the autopilot's link is cut for duration_s mid-learn and the
//                        operator's return, 2 s into the cut (past autopilot_timeout_s), is
//                        denied; the map goes on, and the GPS loss later comes home
//   roudi_kill           SIGKILL to RouDi (real time only): control is not restarted, nothing
//                        crashes, and control stays within its snapshot bounds

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "homeward/control_rt/transition.hpp"
#include "homeward/hil/mission_report.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/ipc/operator_command.hpp"

struct can_frame;

namespace homeward::hil {

class Bench;

/// The kinds above, in the order the fault matrix flies them.
const std::vector<std::string>& fault_kinds();
/// The kinds where the pilot or the autopilot takes the vehicle from homeward.
bool is_takeover_fault(const std::string& type);
/// The kinds where the pilot flips the RC mode switch.
bool is_pilot_fault(const std::string& type);

/// map_corrupt's damage: overwrites 64 bytes a third of the way into the map's first segment,
/// inside some vertex's record, as a failing flash cell would (the store's CRCs must catch it).
/// Returns what it did, or "" when there is no segment to damage.
std::string corrupt_map_record(const std::string& map_dir);

class FaultInjector {
 public:
  /// Throws std::invalid_argument naming an unknown kind or expectation.
  explicit FaultInjector(std::vector<FaultSpec> faults);
  /// "start" faults count from the autopilot's mission start (on_mission_started), not from
  /// the bench's: a real firmware spends its first tens of seconds on the pad settling its EKF.
  /// Without this call they count from the bench's start (the real-time bench, whose simulated
  /// autopilot starts its mission within a second).
  void count_start_from_mission();
  void on_mission_started(int64_t now_ns);

  /// Control's LEARN began (faults with `after: learn` count from here).
  void on_learn_started(int64_t now_ns);
  /// The return began (faults with `after: return` count from here).
  void on_return_started(int64_t now_ns);
  /// The bench failed GPS (faults with `after: gps_loss` count from here).
  void on_gps_lost(int64_t now_ns);

  void apply(int64_t now_ns, Bench& bench);
  bool perception_down(int64_t now_ns) const;
  /// True once, when a killed perception should be started again.
  bool perception_restart_due(int64_t now_ns);
  bool camera_drop(int64_t now_ns) const { return active("camera_drop", now_ns); }
  bool camera_freeze(int64_t now_ns) const { return active("camera_freeze", now_ns); }
  bool camera_black(int64_t now_ns) const { return active("camera_black", now_ns); }
  bool serial_cut(int64_t now_ns) const {
    return active("serial_cut", now_ns) || active("return_denied_in_learn", now_ns);
  }
  /// Noise bytes (serial_garbage) or a lost chunk (serial_loss) on bytes about to be delivered.
  void disturb_serial(int64_t now_ns, std::vector<uint8_t>& bytes);
  bool can_silent(int64_t now_ns) const { return active("can_silent", now_ns); }
  /// Noise frames to put on the bus now (can_garbage).
  int can_garbage(int64_t now_ns, can_frame* out, int capacity);
  bool operator_link_down(int64_t now_ns) const {
    return active("operator_link_loss", now_ns) || active("ground_reflect", now_ns);
  }
  /// ground_reflect: the companion's own ground frames come back to it (a looped radio).
  bool ground_reflect(int64_t now_ns) const { return active("ground_reflect", now_ns); }
  bool control_down(int64_t now_ns) const;
  /// roudi_kill has begun (real time: the runner owns RouDi).
  bool roudi_down(int64_t now_ns) const;
  bool disk_full(int64_t now_ns) const { return active("disk_full", now_ns); }
  /// True once, when map_corrupt should damage the map.
  bool map_corruption_due(int64_t now_ns);
  bool gps_lost_early(int64_t now_ns) const;
  /// The operator's command due now, once each (operator_hold: hold, then resume); kNone if none.
  ipc::CommandType operator_command_due(int64_t now_ns);
  void corrupt(int64_t now_ns, ipc::LocalizationSnapshot& s) const;

  /// Every control tick: control's safety flags and state, to time detection and action.
  void on_tick(int64_t now_ns, uint32_t safety_flags, control::State state);
  void on_autopilot_failsafe(int64_t now_ns);
  /// In real time the bench (another process) injects the one-shot faults on its own view of
  /// the return's start: the autopilot event that names the injection gives its true time.
  void on_autopilot_event(const std::string& text, int64_t t_ns);
  /// Every control tick, after on_tick: the vehicle's true position and velocity (ENU) and the
  /// count of mode switches the autopilot has received, for the drift and takeover figures.
  void on_vehicle(int64_t now_ns, const Eigen::Vector3d& p_enu, const Eigen::Vector3d& v_enu,
                  uint64_t mode_commands);
  /// Settles each fault's observed outcome and pass against the run's result.
  /// map_coverage: the stored map's route over the path flown in LEARN (< 0: unknown).
  void finish(const std::string& result, bool map_intact, double map_coverage);

  std::vector<FaultRecord> records() const { return records_; }

 private:
  struct Live {
    int64_t start_ns = -1;  // -1 until its origin is known
    bool began = false;
    bool restarted = false;
    bool corrupted = false;
    uint32_t flags_before = 0;
    bool held = false, manual = false, failsafe = false, recovered = false;
    bool fired = false;  // a one-shot fault (pilot_takeover...) has been injected
    bool resumed = false;
    bool accepted = false;  // return_without_map, return_denied_in_learn: the return was flown
    int64_t mode_commands_at_start = -1;
    bool hold_started = false, hold_done = false, failsafe_anchored = false;
    Eigen::Vector3d p_hold{0.0, 0.0, 0.0}, p_failsafe{0.0, 0.0, 0.0};
  };
  bool fire_once(const std::string& type, std::size_t i, int64_t now_ns);
  void anchor(const std::string& after, int64_t now_ns);
  bool active(const std::string& type, int64_t now_ns) const;
  /// A fault of this type has begun (one that lasts: a kill, a loss that does not end).
  bool begun(const std::string& type, int64_t now_ns) const;
  bool within(std::size_t i, int64_t now_ns) const;

  std::vector<FaultSpec> faults_;
  std::vector<FaultRecord> records_;
  std::vector<Live> live_;
  bool start_from_mission_ = false;
  uint32_t last_flags_ = 0;
  control::State last_state_ = control::State::kIdle;
  bool attitude_silent_ = false;
  std::mt19937 rng_{12345};
};

}  // namespace homeward::hil
