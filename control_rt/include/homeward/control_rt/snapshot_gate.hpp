#pragma once
// The snapshot jump gate: is a new return snapshot's leaf where the last accepted one's motion
// says it can be? A localization that lands on the wrong stretch of the route, or a corrupt
// snapshot, moves the leaf further than its velocity explains; following it would fly the
// vehicle off the route. Pure logic, table-tested (tests/control/test_snapshot_gate.cpp).
//
// The leaf is compared in the previous trunk's sensor frame, through whichever window links the
// two trunks (the new trunk ahead in the old window, or the old one ahead in the new: the
// vehicle went back along the route). A trunk that neither window links is a jump. The gate
// widens by 1.5 m/s of blind time, VO's dead-reckoning or a gap in the snapshots themselves,
// so that the correction when the view returns is taken; rejected snapshots that keep arriving
// are not blind time, so a persistent bogus jump stays rejected. Only return snapshots are
// gated, and only once anchored on the first one placed on the route (before it, perception is
// still searching, and there is no leaf on the map to compare with).

#include <cstdint>

#include "homeward/common/se3.hpp"
#include "homeward/ipc/localization_snapshot.hpp"

namespace homeward::control {

/// The leaf's position in the trunk sensor frame (the origin of T_trunk_leaf).
Eigen::Vector3d leaf_in_trunk(const ipc::LocalizationSnapshot& s);

/// T_newtrunk_oldtrunk through the two snapshots' windows; false when neither links the other.
bool trunk_to_trunk(const ipc::LocalizationSnapshot& old_s, const ipc::LocalizationSnapshot& new_s,
                    Transform& T_new_old);

struct GateVerdict {
  bool gated = false;  // compared with the last accepted snapshot (anchored, both the return's)
  bool jump = false;
  Transform T_new_old;  // when gated and no jump: the new trunk from the old (identity: same)
};

class SnapshotGate {
 public:
  explicit SnapshotGate(double max_jump_m) : max_jump_m_(max_jump_m) {}

  /// Judges a finite snapshot against the last accepted one (null: none yet). Every finite
  /// snapshot goes through here, accepted or not: its arrival ends any gap.
  GateVerdict judge(const ipc::LocalizationSnapshot& s, const ipc::LocalizationSnapshot* last);
  /// The snapshot judge() let through was taken.
  void accepted(const ipc::LocalizationSnapshot& s);
  /// A placed return snapshot was taken: later ones are gated.
  bool anchored() const { return anchored_; }

 private:
  static constexpr double kBlindWidening_mps = 1.5;
  static constexpr double kGapAllowance_s = 0.1;  // a snapshot gap shorter than this is not blind
  double max_jump_m_;
  bool anchored_ = false;
  int64_t last_vo_ok_image_ns_ = 0;
  int64_t last_received_image_ns_ = 0;  // any finite snapshot, accepted or rejected
};

}  // namespace homeward::control
