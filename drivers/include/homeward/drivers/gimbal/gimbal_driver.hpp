#pragma once
// The gimbal driver: a thread that owns the CAN transport and the GimbalLink and exchanges
// fixed-size values with the control loop through wait-free LatestValue channels.

#include <atomic>
#include <memory>
#include <thread>

#include "homeward/common/latency_histogram.hpp"
#include "homeward/common/latest_value.hpp"
#include "homeward/drivers/can/can_transport.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/drivers/gimbal/gimbal_port.hpp"

namespace homeward::drivers {

class GimbalDriver final : public GimbalPort {
 public:
  /// Opens the bus named in config.bus. Throws std::runtime_error when it cannot.
  explicit GimbalDriver(const GimbalConfig& config);
  ~GimbalDriver() override;
  GimbalDriver(const GimbalDriver&) = delete;
  GimbalDriver& operator=(const GimbalDriver&) = delete;

  void start();
  void stop();

  // Control-loop side.
  void push_command(const GimbalCommand& command) noexcept override { commands_.write(command); }
  bool latest_state(GimbalState& out) noexcept override { return states_.read(out); }

  /// The lateness of the I/O thread's timed wake-ups (a receive timeout's end past the time
  /// asked): read after stop().
  const LatencyHistogram& io_wakeup() const { return wakeup_; }
  /// Whether the I/O thread got SCHED_FIFO: 0 not yet known, 1 yes, -1 no (or not asked).
  int io_realtime() const { return io_realtime_.load(); }

 private:
  void run();
  GimbalConfig config_;
  std::unique_ptr<CanTransport> bus_;
  GimbalLink link_;
  LatestValue<GimbalCommand> commands_;
  LatestValue<GimbalState> states_;
  LatencyHistogram wakeup_;
  std::atomic<int> io_realtime_{0};
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace homeward::drivers
