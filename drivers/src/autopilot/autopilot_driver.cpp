#include "homeward/drivers/autopilot/autopilot_driver.hpp"

#include <algorithm>

#include "homeward/common/clock.hpp"
#include "homeward/common/realtime_thread.hpp"

namespace homeward::drivers {

AutopilotDriver::AutopilotDriver(const AutopilotConfig& config)
    : config_(config), port_(config.device, config.baud), link_(config) {
  mavlink::SecretKey key{};
  if (mavlink::parse_signing_key(config.signing_key_hex, key)) {
    parser_.enable_signing(key, true);
  }
}

AutopilotDriver::~AutopilotDriver() { stop(); }

void AutopilotDriver::start() {
  if (running_.exchange(true)) {
    return;
  }
  thread_ = std::thread([this] { run(); });
}

void AutopilotDriver::stop() {
  if (!running_.exchange(false)) {
    return;
  }
  if (thread_.joinable()) {
    thread_.join();
  }
  port_.close();
}

AutopilotDriverStats AutopilotDriver::stats() {
  stats_.read(last_stats_);
  return last_stats_;
}

void AutopilotDriver::run() {
  const RealtimeGrant grant = make_current_thread_realtime(config_.io_priority, config_.io_cpu);
  timing_.fifo = grant.fifo;
  io_realtime_ = grant.fifo ? 1 : -1;
  uint8_t out[AutopilotLink::kOutputCapacity];
  uint8_t in[512];
  int64_t next_telemetry_ns = 0;
  int64_t next_timing_ns = 0;
  while (running_.load(std::memory_order_relaxed)) {
    exchange(out, in, sizeof(in));
    publish(monotonic_now_ns(), next_telemetry_ns, next_timing_ns);
  }
}

// One pass: what the loop pushed goes to the link and out on the wire, then a wait in poll for
// input, a wake-up from the loop, or the next frame due (at most 5 ms, the telemetry's period).
void AutopilotDriver::exchange(uint8_t* out, uint8_t* in, std::size_t in_size) {
  const int64_t now = monotonic_now_ns();
  port_.ensure_open(now);
  StampedSetpoint sp;
  if (setpoints_.read(sp)) {
    link_.set_setpoint(sp.setpoint);
    pending_wire_ns_ = sp.pushed_ns;
  }
  ModeRequest request;
  while (mode_requests_.try_pop(request)) {
    link_.request_mode(request, now);
  }
  if (missions_.try_pop(mission_)) {
    link_.upload_mission(mission_, now);
  }
  const std::size_t n = link_.produce(now, out);
  if (n > 0 && port_.is_open()) {
    // Command-to-wire ends where the bytes are handed to the kernel.
    if (pending_wire_ns_ > 0) {
      timing_.command_to_wire.record(monotonic_now_ns() - pending_wire_ns_);
      pending_wire_ns_ = 0;
    }
    port_.write(out, n, 5);
  }

  const int64_t before = monotonic_now_ns();
  // Rounded up: a thread at SCHED_FIFO must never spin in poll(0) until a frame is due (it
  // would starve every thread below it on that CPU).
  const int64_t due_ms = (link_.next_due_ns() - before + kNsPerMs - 1) / kNsPerMs;
  const int timeout_ms = static_cast<int>(std::clamp<int64_t>(due_ms, 0, 5));
  if (!port_.is_open()) {
    timespec ts{0, 2'000'000};
    nanosleep(&ts, nullptr);
    return;
  }
  bool woken = false;
  const ssize_t got = port_.read(in, in_size, timeout_ms, wake_.fd(), &woken);
  if (woken) {
    wake_.drain();
  } else if (got == 0 && timeout_ms > 0) {
    timing_.wakeup.record(monotonic_now_ns() - before - timeout_ms * kNsPerMs);
  }
  std::size_t offset = 0;
  while (got > 0 && offset < static_cast<std::size_t>(got)) {
    offset += parser_.push(in + offset, static_cast<std::size_t>(got) - offset);
    mavlink::Frame frame;
    while (parser_.next(frame)) {
      link_.on_frame(frame, monotonic_now_ns());
    }
  }
}

void AutopilotDriver::publish(int64_t t, int64_t& next_telemetry_ns, int64_t& next_timing_ns) {
  ModeResult result;
  if (link_.take_mode_result(result)) {
    mode_results_.try_push(result);
  }
  if (const auto mission_result = link_.take_mission_result()) {
    mission_results_.try_push(*mission_result);
  }
  if (t >= next_timing_ns) {
    // The percentiles walk the histograms: once a second, not every pass.
    io_stats_.command_to_wire_p50_us = timing_.command_to_wire.percentile_us(0.50);
    io_stats_.command_to_wire_p99_us = timing_.command_to_wire.percentile_us(0.99);
    io_stats_.command_to_wire_max_us = timing_.command_to_wire.max_us();
    io_stats_.wakeup_p99_us = timing_.wakeup.percentile_us(0.99);
    io_stats_.wakeup_max_us = timing_.wakeup.max_us();
    next_timing_ns = t + kNsPerSecond;
  }
  if (t >= next_telemetry_ns) {
    AutopilotTelemetry telemetry = link_.telemetry(t);
    telemetry.frames_dropped = parser_.stats().dropped_total();
    telemetry_.write(telemetry);
    io_stats_.serial = port_.stats();
    io_stats_.parser = parser_.stats();
    stats_.write(io_stats_);
    next_telemetry_ns = t + 5 * kNsPerMs;
  }
}

}  // namespace homeward::drivers
