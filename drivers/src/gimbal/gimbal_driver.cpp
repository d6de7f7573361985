#include "homeward/drivers/gimbal/gimbal_driver.hpp"

#include <algorithm>

#include "homeward/common/clock.hpp"
#include "homeward/common/realtime_thread.hpp"

namespace homeward::drivers {

GimbalDriver::GimbalDriver(const GimbalConfig& config)
    : config_(config), bus_(open_can_transport(config.bus)), link_(config) {}

GimbalDriver::~GimbalDriver() { stop(); }

void GimbalDriver::start() {
  if (!running_.exchange(true)) {
    thread_ = std::thread([this] { run(); });
  }
}

void GimbalDriver::stop() {
  if (running_.exchange(false) && thread_.joinable()) {
    thread_.join();
  }
}

void GimbalDriver::run() {
  io_realtime_ = make_current_thread_realtime(config_.io_priority, config_.io_cpu).fifo ? 1 : -1;
  can_frame out[GimbalLink::kMaxFramesOut];
  int64_t next_state_ns = 0;
  while (running_.load(std::memory_order_relaxed)) {
    GimbalCommand command;
    if (commands_.read(command)) {
      link_.set_command(command);
    }
    const int64_t now = monotonic_now_ns();
    const std::size_t n = link_.produce(now, out);
    for (std::size_t i = 0; i < n; ++i) {
      bus_->send(out[i]);
    }
    const int64_t before = monotonic_now_ns();
    // Rounded up: at SCHED_FIFO a poll(0) spin until the next frame would starve the CPU.
    const int64_t due_ms = (link_.next_due_ns() - before + kNsPerMs - 1) / kNsPerMs;
    const int timeout_ms = static_cast<int>(std::clamp<int64_t>(due_ms, 0, 2));
    can_frame in{};
    const int got = bus_->receive(in, timeout_ms);
    if (got == 1) {
      link_.on_frame(in, monotonic_now_ns());
    } else if (got == 0 && timeout_ms > 0) {
      wakeup_.record(monotonic_now_ns() - before - timeout_ms * kNsPerMs);
    }
    const int64_t t = monotonic_now_ns();
    if (t >= next_state_ns) {
      states_.write(link_.state(t));
      next_state_ns = t + 5 * kNsPerMs;
    }
  }
}

}  // namespace homeward::drivers
