#include "homeward/drivers/autopilot/autopilot_driver.hpp"

#include <algorithm>

#include "homeward/common/clock.hpp"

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
  uint8_t out[AutopilotLink::kOutputCapacity];
  uint8_t in[512];
  int64_t next_telemetry_ns = 0;
  while (running_.load(std::memory_order_relaxed)) {
    const int64_t now = monotonic_now_ns();
    port_.ensure_open(now);

    AttitudeSetpoint sp;
    if (setpoints_.read(sp)) {
      link_.set_setpoint(sp);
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
      port_.write(out, n, 5);
    }

    // Sleep in poll until input, the next frame due, or 2 ms (the latency of a new setpoint).
    const int64_t due_ms = (link_.next_due_ns() - monotonic_now_ns()) / kNsPerMs;
    const int timeout_ms = static_cast<int>(std::clamp<int64_t>(due_ms, 0, 2));
    if (port_.is_open()) {
      const ssize_t got = port_.read(in, sizeof(in), timeout_ms);
      if (got > 0) {
        std::size_t offset = 0;
        while (offset < static_cast<std::size_t>(got)) {
          offset += parser_.push(in + offset, static_cast<std::size_t>(got) - offset);
          mavlink::Frame frame;
          while (parser_.next(frame)) {
            link_.on_frame(frame, monotonic_now_ns());
          }
        }
      }
    } else {
      timespec ts{0, 2'000'000};
      nanosleep(&ts, nullptr);
    }

    const int64_t t = monotonic_now_ns();
    ModeResult result;
    if (link_.take_mode_result(result)) {
      mode_results_.try_push(result);
    }
    if (const auto mission_result = link_.take_mission_result()) {
      mission_results_.try_push(*mission_result);
    }
    if (t >= next_telemetry_ns) {
      AutopilotTelemetry telemetry = link_.telemetry(t);
      telemetry.frames_dropped = parser_.stats().dropped_total();
      telemetry_.write(telemetry);
      stats_.write(AutopilotDriverStats{port_.stats(), parser_.stats()});
      next_telemetry_ns = t + 5 * kNsPerMs;
    }
  }
}

}  // namespace homeward::drivers
