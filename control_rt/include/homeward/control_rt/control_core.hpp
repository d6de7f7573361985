#pragma once
// One cycle of the control loop, as pure logic: the newest inputs and the time in, the commands
// for the autopilot and the gimbal, the status and any state transitions out. No I/O, no clock,
// no allocation, no lock: ControlProcess (the I/O shell) and homeward-rtbench call step() from
// the SCHED_FIFO thread, the tests call it with a fake clock.

#include <array>
#include <cstddef>
#include <cstdint>

#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/gimbal_controller.hpp"
#include "homeward/control_rt/hold_target.hpp"
#include "homeward/control_rt/mode_authority.hpp"
#include "homeward/control_rt/path_follower.hpp"
#include "homeward/control_rt/safety_monitor.hpp"
#include "homeward/control_rt/snapshot_gate.hpp"
#include "homeward/control_rt/state_machine.hpp"
#include "homeward/drivers/autopilot/autopilot_types.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/ipc/operator_command.hpp"

namespace homeward::control {

struct ControlInputs {
  int64_t now_ns = 0;
  /// The newest snapshot, and whether it arrived since the last cycle.
  const ipc::LocalizationSnapshot* snapshot = nullptr;
  bool snapshot_new = false;
  const drivers::AutopilotTelemetry* autopilot = nullptr;
  const drivers::GimbalState* gimbal = nullptr;
  /// Operator commands that arrived since the last cycle, oldest first.
  const ipc::OperatorCommand* commands = nullptr;
  std::size_t command_count = 0;
  /// When the operator link was last heard (a command or a ground heartbeat); 0: never.
  int64_t operator_heard_ns = 0;
  /// The outcome of the last mode request, when it arrived this cycle.
  const drivers::ModeResult* mode_result = nullptr;
  /// The loop runs at SCHED_FIFO with its memory locked. Without it (and without
  /// rt.allow_non_rt) the commands that make homeward fly the vehicle are denied: a loop whose
  /// latency is not bounded must not hold the autopilot. The lockstep bench, on simulated time,
  /// has no wall-clock deadline to miss and leaves it true.
  bool rt_granted = true;
};

struct ControlOutputs {
  bool send_setpoint = false;
  drivers::AttitudeSetpoint setpoint;
  bool send_gimbal = false;
  drivers::GimbalCommand gimbal;
  bool request_mode = false;
  drivers::ModeRequest mode;
  std::array<Transition, 4> transitions{};
  std::size_t transition_count = 0;
  /// Transitions that did not fit in `transitions` this cycle (counted in
  /// ControlCore::transitions_dropped(), never silently).
  std::size_t transitions_dropped = 0;
  ipc::ControlStatus status;
  FollowOutput follow;  // the follower's internals, for logs and the bench's trajectory file
};

class ControlCore {
 public:
  explicit ControlCore(const ControlConfig& config);
  void step(const ControlInputs& in, ControlOutputs& out);
  State state() const { return machine_.state(); }
  const ModeAuthority& authority() const { return authority_; }
  /// Mode requests the core made (refused ones, after a takeover, are not made).
  uint32_t mode_requests() const { return mode_requests_; }
  /// Transitions that did not fit in one cycle's outputs.
  uint64_t transitions_dropped() const { return transitions_dropped_; }
  /// Setpoints or gimbal commands that came out of the follower non-finite and were replaced
  /// by a level hover (and the follower's integral reset).
  uint64_t nonfinite_commands() const { return nonfinite_commands_; }
  /// The firmware's parameters as last read, and what they mean (kPending until read).
  const FirmwareCheck& firmware() const { return firmware_; }

 private:
  void transition(std::optional<Transition> t, ControlOutputs& out);
  void accept_snapshot(const ipc::LocalizationSnapshot& s, int64_t now_ns);
  bool build_follow_input(int64_t now_ns, FollowInput& in) const;
  void request(drivers::FlightMode mode, int64_t now_ns, ControlOutputs& out, bool release = false);
  ipc::CommandVerdict on_command(ipc::CommandType command, int64_t now_ns, ControlOutputs& out);
  void watch_authority(const drivers::AutopilotTelemetry& autopilot, int64_t now_ns,
                       ControlOutputs& out);
  ipc::CommandVerdict deny_return(int64_t now_ns) const;
  void guard_finite(int64_t now_ns, ControlOutputs& out);
  void on_state_entered(const Transition& t, ControlOutputs& out);
  /// The gimbal controller starts from the gimbal's measured joints, once a current Status has
  /// them (forgotten on entering each vision state).
  void take_measured_gimbal();
  /// The last accepted snapshot is the return's, placed on the route: a path to follow.
  bool on_route() const;
  /// An accepted snapshot within snapshot_hold_s: an estimate HOLD can hold on.
  bool snapshot_fresh(int64_t now_ns) const;
  void set_hold_target(int64_t now_ns);
  void hold(int64_t now_ns, bool have_path, FollowInput& fin, ControlOutputs& out);
  // step()'s parts, in order.
  void begin_cycle(const ControlInputs& in, ControlOutputs& out);
  void take_commands(const ControlInputs& in, ControlOutputs& out);
  void watch_gps(const ControlInputs& in, ControlOutputs& out);
  SafetyInputs safety_inputs(const ControlInputs& in) const;
  void watch_arrival(int64_t now_ns, bool have_path, const FollowInput& fin, ControlOutputs& out);
  void command(const ControlInputs& in, bool have_path, FollowInput& fin, ControlOutputs& out);
  void fill_status(const ControlInputs& in, const SafetyVerdict& verdict, uint8_t telemetry_missing,
                   ControlOutputs& out) const;

  /// Once per reading of the firmware's parameters: what homeward flies by and may fly.
  void take_firmware_parameters(const drivers::AutopilotTelemetry& autopilot);
  /// start-mission and learn wait for the firmware's parameters and are refused by an unfit one.
  bool firmware_verdict(ipc::CommandType command, ipc::CommandVerdict& verdict) const;

  ControlConfig config_;
  ModeAuthority authority_;
  FirmwareCheck firmware_;
  uint32_t firmware_generation_ = 0;
  drivers::FlightMode reported_mode_ = drivers::FlightMode::kUnknown;
  uint8_t telemetry_missing_ = 0;   // the autopilot messages below their rate, this cycle
  bool autopilot_link_ok_ = false;  // the autopilot's heartbeat heard within its timeout
  bool rt_ok_ = true;               // the loop is real time, or rt.allow_non_rt
  double dt_s_ = 0.0;               // this cycle's step
  uint32_t mode_requests_ = 0;
  uint64_t transitions_dropped_ = 0;
  uint64_t nonfinite_commands_ = 0;
  bool takeover_this_cycle_ = false;  // no hand-back in the cycle the pilot took over
  int64_t gps_lost_ns_ = -1;          // when the autopilot last reported GPS lost; -1: it has GPS
  int64_t vision_since_ns_ = 0;       // when the vehicle last began to fly on vision
  ipc::PerceptionMode perception_mode_ = ipc::PerceptionMode::kIdle;  // what perception is to do
  const drivers::AutopilotTelemetry* autopilot_ = nullptr;            // this cycle's, or null
  const drivers::GimbalState* gimbal_ = nullptr;                      // this cycle's, or null
  HoldTarget hold_target_;
  SnapshotGate gate_;
  PathFollower follower_;
  GimbalController gimbal_controller_;
  SafetyMonitor monitor_;
  StateMachine machine_;

  ipc::LocalizationSnapshot snapshot_{};  // the last valid one
  bool snapshot_seen_ = false;
  int64_t snapshot_ns_ = 0;
  bool snapshot_invalid_ = false;
  bool snapshot_jump_ = false;
  double capture_to_command_ms_ = 0.0;
  bool localization_good_ = false;
  int64_t localization_good_ns_ = 0;

  int64_t gps_bad_since_ns_ = -1;
  uint32_t next_mode_id_ = 1;
  bool mode_pending_ = false;
  int64_t mode_sent_ns_ = 0;
  uint32_t mode_pending_id_ = 0;
  bool mode_rejected_ = false;
  int64_t last_step_ns_ = -1;
  Transition last_transition_{};
  uint64_t cycles_ = 0;
  ipc::ControlStatus::Verdict verdicts_[ipc::ControlStatus::kVerdicts] = {};
  uint32_t verdict_count_ = 0;
};

}  // namespace homeward::control
