#pragma once
// The lockstep bench's side of ControlLoopBody: the loop body homeward-control runs, with its
// ports on the simulated clock instead of threads and iceoryx. The autopilot and gimbal ports
// drive the drivers' protocol halves (AutopilotLink, GimbalLink) that the bench's byte exchange
// feeds; snapshots reach the loop at the time perception published them; the ground link's
// commands are relayed as homeward-control's helper relays them (relay_ground_commands).
// Deterministic: everything happens at the time set_time() gave.

#include <deque>

#include "homeward/control_rt/control_loop_body.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"

namespace homeward::hil {

class LockstepPorts {
 public:
  LockstepPorts(drivers::AutopilotLink& autopilot, drivers::GimbalLink& gimbal);

  /// The simulated time of the next loop cycle.
  void set_time(int64_t now_ns) { now_ns_ = now_ns; }
  /// A snapshot perception published at its publish_t_ns; in the order published.
  void publish_snapshot(const ipc::LocalizationSnapshot& s) { in_flight_.push_back(s); }
  /// A command for the loop (the ground link's, through relay_ground_commands).
  void push_command(const ipc::OperatorCommand& c) { commands_.push_back(c); }
  /// The ports a ControlLoopBody reads (valid while this object lives).
  control::LoopPorts ports();

  // The bench's view, for its records: the snapshot the loop took last, and whether that was in
  // the last cycle.
  bool have_snapshot() const { return snapshots_.have; }
  bool snapshot_new() const { return snapshots_.fresh; }
  const ipc::LocalizationSnapshot& snapshot() const { return snapshots_.last; }

 private:
  struct Autopilot final : drivers::AutopilotPort {
    drivers::AutopilotLink& link;
    const int64_t& now_ns;
    Autopilot(drivers::AutopilotLink& l, const int64_t& now) : link(l), now_ns(now) {}
    void push_setpoint(const drivers::AttitudeSetpoint& sp) noexcept override {
      link.set_setpoint(sp);
    }
    bool push_mode_request(const drivers::ModeRequest& r) noexcept override;
    bool latest_telemetry(drivers::AutopilotTelemetry& out) noexcept override;
    bool take_mode_result(drivers::ModeResult& out) noexcept override {
      return link.take_mode_result(out);
    }
  };
  struct Gimbal final : drivers::GimbalPort {
    drivers::GimbalLink& link;
    const int64_t& now_ns;
    Gimbal(drivers::GimbalLink& l, const int64_t& now) : link(l), now_ns(now) {}
    void push_command(const drivers::GimbalCommand& c) noexcept override { link.set_command(c); }
    bool latest_state(drivers::GimbalState& out) noexcept override;
  };
  struct Snapshots final : control::SnapshotSource {
    std::deque<ipc::LocalizationSnapshot>& in_flight;
    const int64_t& now_ns;
    ipc::LocalizationSnapshot last;
    bool have = false;
    bool fresh = false;
    Snapshots(std::deque<ipc::LocalizationSnapshot>& q, const int64_t& now)
        : in_flight(q), now_ns(now) {}
    bool take_latest(ipc::LocalizationSnapshot& out) override;
  };
  struct Commands final : control::CommandSource {
    std::deque<ipc::OperatorCommand>& queue;
    explicit Commands(std::deque<ipc::OperatorCommand>& q) : queue(q) {}
    bool take(ipc::OperatorCommand& out) override;
  };

  int64_t now_ns_ = 0;
  std::deque<ipc::LocalizationSnapshot> in_flight_;
  std::deque<ipc::OperatorCommand> commands_;
  Autopilot autopilot_;
  Gimbal gimbal_;
  Snapshots snapshots_;
  Commands command_source_;
};

}  // namespace homeward::hil
