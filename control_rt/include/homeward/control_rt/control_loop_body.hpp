#pragma once
// The control loop's body: one cycle of homeward-control, the class that homeward-control,
// homeward-rtbench, the lockstep bench and the allocation test all run. It takes the newest
// LocalizationSnapshot and the operator's commands from their sources (iceoryx in the
// processes, the bench's simulated processes in lockstep), reads the drivers' ports, steps
// ControlCore, and hands its commands to the drivers and its report and transitions to the
// process's helper thread (or the bench). Everything it touches is allocated in the
// constructor: a cycle never allocates, locks, blocks or logs.
//
// Threads: cycle() on the RT loop's thread only; take_report() and take_transition() on one
// other thread (the helper that publishes and logs).

#include <array>
#include <cstdint>
#include <memory>

#include "homeward/common/latest_value.hpp"
#include "homeward/common/spsc_ring.hpp"
#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/control_log.hpp"
#include "homeward/control_rt/loop_sources.hpp"
#include "homeward/control_rt/rt_loop.hpp"
#include "homeward/control_rt/transition.hpp"
#include "homeward/drivers/autopilot/autopilot_port.hpp"
#include "homeward/drivers/gimbal/gimbal_port.hpp"
#include "homeward/ipc/messages.hpp"

namespace homeward::control {

/// What the loop hands the helper thread each cycle (latest value wins).
struct LoopReport {
  ipc::ControlStatus status;
  ipc::Phase phase = ipc::Phase::kIdle;  // of the newest snapshot, for the ground link
  bool localized = false;
  uint32_t inliers = 0;
  drivers::AutopilotTelemetry autopilot;
  drivers::GimbalState gimbal;
  FirmwareCheck firmware;  // what the firmware's parameters, as read, mean (ControlCore)
};

/// What one loop body reads and drives. gimbal may be null (the bus could not be opened: the
/// safety monitor sees it offline).
struct LoopPorts {
  SnapshotSource* snapshots = nullptr;
  CommandSource* commands = nullptr;
  drivers::AutopilotPort* autopilot = nullptr;
  drivers::GimbalPort* gimbal = nullptr;
  /// Simulated time (the lockstep bench): there is no wall-clock deadline to miss, so the
  /// loop counts as real time (ControlInputs::rt_granted) without an RtLoop attached.
  bool simulated_time = false;
};

class ControlLoopBody final : public LoopBody {
 public:
  /// Subscribes to the snapshot and command topics (iceoryx's runtime must be initialised).
  ControlLoopBody(const ControlConfig& config, drivers::AutopilotPort& autopilot,
                  drivers::GimbalPort* gimbal);
  /// Reads the given sources (they outlive the body).
  ControlLoopBody(const ControlConfig& config, const LoopPorts& ports);

  /// The loop whose wake-up statistics go into ControlStatus (read once a second, on the loop
  /// thread that writes them). Set before the loop starts.
  void attach(const RtLoop& loop) { loop_ = &loop; }
  /// The flight log each cycle goes to (optional). Set before the loop starts.
  void set_log(ControlLog* log) { log_ = log; }

  void cycle(int64_t now_ns, int64_t deadline_ns) override;

  // Helper-thread side.
  bool take_report(LoopReport& out) { return reports_.read(out); }
  bool take_transition(Transition& out) { return transitions_.try_pop(out); }
  /// Transitions the ring could not hold (the helper fell behind): counted, never blocking.
  uint64_t transitions_dropped() const { return transitions_dropped_.load(); }

  State state() const { return core_.state(); }

 private:
  void read_inputs(int64_t now_ns, ControlInputs& in);
  void write_outputs();
  void write_report();

  std::unique_ptr<IpcSnapshotSource> own_snapshots_;  // the iceoryx sources, when it made them
  std::unique_ptr<IpcCommandSource> own_commands_;
  LoopPorts ports_;
  const RtLoop* loop_ = nullptr;
  ControlLog* log_ = nullptr;
  ControlCore core_;
  LatestValue<LoopReport> reports_;
  SpscRing<Transition, 64> transitions_;
  std::atomic<uint64_t> transitions_dropped_{0};

  std::unique_ptr<ipc::LocalizationSnapshot> snapshot_;
  bool have_snapshot_ = false;
  std::array<ipc::OperatorCommand, 8> command_buffer_{};
  int64_t operator_heard_ns_ = 0;
  drivers::AutopilotTelemetry telemetry_;
  drivers::GimbalState gimbal_state_;
  drivers::ModeResult mode_result_;
  ControlOutputs out_;
  LoopReport report_;
  uint64_t cycles_ = 0;
  uint32_t wake_p50_us_ = 0, wake_p99_us_ = 0, wake_max_us_ = 0, compute_p99_us_ = 0;
};

}  // namespace homeward::control
