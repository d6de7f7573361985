#pragma once
// The world around the control loop, scripted so that every state and every fault path of the
// safety model happens within one round of about 22 s, over the very interfaces that
// homeward-control meets in flight: LocalizationSnapshots and OperatorCommands published
// through iceoryx (a real RouDi), the simulated autopilot speaking MAVLink 2 on a
// pseudo-terminal (the real AutopilotDriver opens its slave as it would /dev/ttyUSB0), and the
// simulated DroneCAN gimbal on a userspace CAN bus this script hosts. homeward-rtbench and the
// real-time allocation test fly the real ControlLoopBody against it.
//
// One round (seconds from its start; the cause control should give in brackets):
//   0.0  GPS restored; 0.5 operator LEARN                        IDLE/MANUAL -> LEARN [operator]
//   2.0  GPS lost at the autopilot                                LEARN -> RETURN [GPS lost]
//   5.0  snapshots stop for 1 s                                   RETURN -> HOLD [stale] -> RETURN
//   8.0  1 s of snapshots with a NaN                              -> HOLD [invalid] -> RETURN
//  10.0  1 s of snapshots 6 m from where the leaf can be          -> HOLD [jump] -> RETURN
//  12.0  1.5 s of 5 inliers                                       -> HOLD [weak] -> RETURN
//  15.0  the route's start reached                                RETURN -> HOME_HOVER [arrived]
//  17.0  even rounds: the pilot's RC mode switch                  -> MANUAL [pilot takeover]
//        odd rounds: snapshots stop for 3 s                       -> HOLD [stale] -> MANUAL [lost]
//  22.0  the round ends (the next begins with the operator's LEARN from MANUAL)
// The script runs on its own thread at 500 Hz (SCHED_FIFO at options.priority where granted, so
// that under load the world stays on its timeline), and logs each step it plays.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

namespace homeward::hil {

struct LoopScriptOptions {
  std::string can_path = "/tmp/homeward-loop-script-can.sock";  // the userspace bus it hosts
  int priority = 60;                                            // below the loop's
  int cpu = -1;                                                 // pin the script's thread
  double round_s = 22.0;
  bool log_steps = true;  // one line on stderr per scripted step
};

class LoopScript {
 public:
  /// Opens the pseudo-terminal and the CAN bus; iceoryx's runtime must be initialised.
  explicit LoopScript(const LoopScriptOptions& options = {});
  ~LoopScript();
  LoopScript(const LoopScript&) = delete;
  LoopScript& operator=(const LoopScript&) = delete;

  /// What homeward-control's drivers open: the pty's slave and the bus's spec.
  const std::string& autopilot_device() const;
  std::string gimbal_bus() const;

  void start();
  void stop();
  /// Rounds begun so far.
  uint64_t rounds() const { return rounds_.load(); }
  /// Whether the script's thread got SCHED_FIFO.
  bool realtime() const { return realtime_.load(); }

 private:
  class World;
  void run();

  LoopScriptOptions options_;
  std::unique_ptr<World> world_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> rounds_{0};
  std::atomic<bool> realtime_{false};
  std::thread thread_;
};

}  // namespace homeward::hil
