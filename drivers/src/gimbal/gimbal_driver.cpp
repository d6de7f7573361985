#include "homeward/drivers/gimbal/gimbal_driver.hpp"

#include <algorithm>

#include "homeward/common/clock.hpp"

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
    const int64_t due_ms = (link_.next_due_ns() - monotonic_now_ns()) / kNsPerMs;
    can_frame in{};
    if (bus_->receive(in, static_cast<int>(std::clamp<int64_t>(due_ms, 0, 2))) == 1) {
      link_.on_frame(in, monotonic_now_ns());
    }
    const int64_t t = monotonic_now_ns();
    if (t >= next_state_ns) {
      states_.write(link_.state(t));
      next_state_ns = t + 5 * kNsPerMs;
    }
  }
}

}  // namespace homeward::drivers
