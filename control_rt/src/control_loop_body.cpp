#include "homeward/control_rt/control_loop_body.hpp"

namespace homeward::control {

ControlLoopBody::ControlLoopBody(const ControlConfig& config, drivers::AutopilotPort& autopilot,
                                 drivers::GimbalPort* gimbal)
    : own_snapshots_(std::make_unique<IpcSnapshotSource>()),
      own_commands_(std::make_unique<IpcCommandSource>()),
      ports_{own_snapshots_.get(), own_commands_.get(), &autopilot, gimbal, false},
      core_(config),
      snapshot_(std::make_unique<ipc::LocalizationSnapshot>()) {}

ControlLoopBody::ControlLoopBody(const ControlConfig& config, const LoopPorts& ports)
    : ports_(ports), core_(config), snapshot_(std::make_unique<ipc::LocalizationSnapshot>()) {}

void ControlLoopBody::read_inputs(int64_t now_ns, ControlInputs& in) {
  in.now_ns = now_ns;
  in.snapshot_new = ports_.snapshots->take_latest(*snapshot_);
  have_snapshot_ = have_snapshot_ || in.snapshot_new;
  in.snapshot = have_snapshot_ ? snapshot_.get() : nullptr;
  std::size_t n = 0;
  while (n < command_buffer_.size() && ports_.commands->take(command_buffer_[n])) {
    ++n;
  }
  if (n > 0) {
    operator_heard_ns_ = now_ns;
  }
  in.commands = command_buffer_.data();
  in.command_count = n;
  in.operator_heard_ns = operator_heard_ns_;
  ports_.autopilot->latest_telemetry(telemetry_);
  in.autopilot = &telemetry_;
  if (ports_.gimbal != nullptr) {
    ports_.gimbal->latest_state(gimbal_state_);
    in.gimbal = &gimbal_state_;
  }
  in.mode_result = ports_.autopilot->take_mode_result(mode_result_) ? &mode_result_ : nullptr;
  // Read on the loop thread, which wrote them before its first cycle.
  in.rt_granted = ports_.simulated_time ||
                  (loop_ != nullptr && loop_->stats().realtime && loop_->stats().memory_locked);
}

void ControlLoopBody::write_outputs() {
  if (out_.send_setpoint) {
    ports_.autopilot->push_setpoint(out_.setpoint);
  }
  if (out_.request_mode) {
    ports_.autopilot->push_mode_request(out_.mode);
  }
  if (out_.send_gimbal && ports_.gimbal != nullptr) {
    ports_.gimbal->push_command(out_.gimbal);
  }
  for (std::size_t i = 0; i < out_.transition_count; ++i) {
    if (!transitions_.try_push(out_.transitions[i])) {
      transitions_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  if (out_.transitions_dropped > 0) {  // more in one cycle than the outputs hold
    transitions_dropped_.fetch_add(out_.transitions_dropped, std::memory_order_relaxed);
  }
}

void ControlLoopBody::write_report() {
  // The loop's own wake-up figures, refreshed once every 50 cycles (about a second at 50 Hz):
  // the histogram's percentiles walk its buckets, too much to do every cycle.
  if (loop_ != nullptr && cycles_ % 50 == 0) {
    const RtLoopStats& st = loop_->stats();
    wake_p50_us_ = static_cast<uint32_t>(st.wakeup.percentile_us(0.50));
    wake_p99_us_ = static_cast<uint32_t>(st.wakeup.percentile_us(0.99));
    wake_max_us_ = static_cast<uint32_t>(st.wakeup.max_us());
    compute_p99_us_ = static_cast<uint32_t>(st.compute.percentile_us(0.99));
  }
  report_.status = out_.status;
  report_.phase = have_snapshot_ ? snapshot_->phase : ipc::Phase::kIdle;
  report_.localized = have_snapshot_ && snapshot_->localized;
  report_.inliers = have_snapshot_ ? snapshot_->localization_inliers : 0;
  report_.status.wakeup_p50_us = wake_p50_us_;
  report_.status.wakeup_p99_us = wake_p99_us_;
  report_.status.wakeup_max_us = wake_max_us_;
  report_.status.compute_p99_us = compute_p99_us_;
  report_.status.deadline_misses = loop_ != nullptr ? loop_->stats().deadline_misses : 0;
  report_.autopilot = telemetry_;
  report_.gimbal = gimbal_state_;
  report_.firmware = core_.firmware();
  reports_.write(report_);
}

void ControlLoopBody::cycle(int64_t now_ns, int64_t deadline_ns) {
  ++cycles_;
  ControlInputs in;
  read_inputs(now_ns, in);
  core_.step(in, out_);
  write_outputs();
  write_report();
  if (log_ != nullptr) {
    log_->on_cycle(in, out_, now_ns - deadline_ns);
  }
}

}  // namespace homeward::control
