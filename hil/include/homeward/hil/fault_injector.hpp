#pragma once
// Faults on cue, from the scenario's `faults` list, and what the system did about each: the
// first safety transition after a fault began is its detection (how long after, and into which
// state). Kinds:
//   camera_freeze        no frames reach perception for duration_s
//   autopilot_link_loss  the serial link drops every byte both ways
//   gimbal_silent        the gimbal node stops publishing (power loss)
//   gimbal_jam           the gimbal's joints stop moving
//   snapshot_corrupt     snapshots carry NaNs
//   localization_jump    snapshots' T_leaf_trunk jumps sideways by magnitude metres
//   perception_latency   snapshots reach control magnitude ms late
//   gust                 an extra wind of magnitude m/s from the north

#include <cstdint>
#include <string>
#include <vector>

#include "homeward/control_rt/transition.hpp"
#include "homeward/hil/mission_report.hpp"
#include "homeward/hil/scenario.hpp"
#include "homeward/ipc/localization_snapshot.hpp"

namespace homeward::hil {

class Bench;

class FaultInjector {
 public:
  /// Throws std::invalid_argument naming an unknown kind.
  explicit FaultInjector(std::vector<FaultSpec> faults);

  void apply(int64_t now_ns, Bench& bench);
  bool camera_down(int64_t now_ns) const { return active("camera_freeze", now_ns); }
  bool autopilot_link_down(int64_t now_ns) const { return active("autopilot_link_loss", now_ns); }
  double extra_latency_ms(int64_t now_ns) const;
  void corrupt(int64_t now_ns, ipc::LocalizationSnapshot& s) const;
  void on_transition(const control::Transition& t, int64_t now_ns);

  std::vector<FaultRecord> records() const { return records_; }
  void set_map_intact(bool intact);

 private:
  bool active(const std::string& type, int64_t now_ns) const;
  std::vector<FaultSpec> faults_;
  std::vector<FaultRecord> records_;
  std::vector<bool> started_;
};

}  // namespace homeward::hil
