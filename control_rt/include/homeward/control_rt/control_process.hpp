#pragma once
// homeward-control's I/O shell: the drivers' threads, iceoryx, the RT loop around ControlCore,
// and a helper thread that publishes VehicleState and ControlStatus and logs transitions. The
// loop thread only takes (iceoryx take(), LatestValue and SpscRing reads), steps the core and
// writes to rings: it never publishes, logs or blocks.

#include <atomic>
#include <cstdint>
#include <memory>

#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/rt_loop.hpp"

namespace homeward::drivers {
class AutopilotDriver;
class GimbalDriver;
class UdpSocket;
}  // namespace homeward::drivers

namespace homeward::control {

class ControlLoopBody;
class GroundLink;

class ControlProcess {
 public:
  explicit ControlProcess(const ControlConfig& config) : config_(config) {}
  /// Runs until stop becomes true. iceoryx's runtime must be initialised. Returns an exit code.
  int run(const std::atomic<bool>& stop);
  /// The loop's statistics after run() returned.
  const RtLoopStats& loop_stats() const { return stats_; }

 private:
  class Helper;
  RtLoopOptions loop_options() const;
  std::unique_ptr<GroundLink> open_ground(std::unique_ptr<drivers::UdpSocket>& socket) const;
  /// The helper thread's loop until stop: logs transitions, serves the ground link, publishes.
  void serve(const std::atomic<bool>& stop, const RtLoop& loop, ControlLoopBody& body,
             drivers::AutopilotDriver& autopilot, const drivers::GimbalDriver* gimbal);
  // The ground link's signing timestamp, kept beside its key file (signing_timestamp_file.hpp).
  void restore_ground_timestamp(GroundLink& ground) const;
  void store_ground_timestamp(const GroundLink& ground) const;

  ControlConfig config_;
  RtLoopStats stats_;
};

}  // namespace homeward::control
