#include "homeward/control_rt/snapshot_gate.hpp"

#include <algorithm>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::control {

Eigen::Vector3d leaf_in_trunk(const ipc::LocalizationSnapshot& s) {
  return ipc::from_msg(s.T_leaf_trunk).inverse().r();
}

bool trunk_to_trunk(const ipc::LocalizationSnapshot& old_s, const ipc::LocalizationSnapshot& new_s,
                    Transform& T_new_old) {
  if (new_s.trunk_vertex_id == old_s.trunk_vertex_id) {
    T_new_old = Transform();
    return true;
  }
  for (uint32_t i = 0; i < old_s.window_count; ++i) {
    if (old_s.window[i].id == new_s.trunk_vertex_id) {
      T_new_old = ipc::from_msg(old_s.window[i].T_trunk_vertex).inverse();
      return true;
    }
  }
  for (uint32_t i = 0; i < new_s.window_count; ++i) {
    if (new_s.window[i].id == old_s.trunk_vertex_id) {
      T_new_old = ipc::from_msg(new_s.window[i].T_trunk_vertex);
      return true;
    }
  }
  return false;
}

GateVerdict SnapshotGate::judge(const ipc::LocalizationSnapshot& s,
                                const ipc::LocalizationSnapshot* last) {
  const int64_t previous_received_ns =
      last_received_image_ns_ > 0 ? last_received_image_ns_ : s.image_t_ns;
  last_received_image_ns_ = s.image_t_ns;
  GateVerdict v;
  if (last == nullptr || s.phase != ipc::Phase::kReturn || last->phase != ipc::Phase::kReturn ||
      !anchored_) {
    return v;
  }
  v.gated = true;
  if (!trunk_to_trunk(*last, s, v.T_new_old)) {
    v.jump = true;  // further along (or back along) the route than a frame allows
    return v;
  }
  const double dt = std::max(0.0, ns_to_seconds(s.image_t_ns - last->image_t_ns));
  const Eigen::Vector3d velocity(last->leaf_velocity_in_trunk_mps[0],
                                 last->leaf_velocity_in_trunk_mps[1],
                                 last->leaf_velocity_in_trunk_mps[2]);
  const Eigen::Vector3d predicted = leaf_in_trunk(*last) + velocity * dt;
  const Eigen::Vector3d p_new_in_old = v.T_new_old.inverse() * leaf_in_trunk(s);
  const double vo_blind_s =
      last->vo_ok ? 0.0 : std::max(0.0, ns_to_seconds(s.image_t_ns - last_vo_ok_image_ns_));
  const double gap_s =
      std::max(0.0, ns_to_seconds(s.image_t_ns - previous_received_ns) - kGapAllowance_s);
  const double blind_s = std::max(vo_blind_s, gap_s);
  v.jump = (p_new_in_old - predicted).norm() > max_jump_m_ + kBlindWidening_mps * blind_s;
  return v;
}

void SnapshotGate::accepted(const ipc::LocalizationSnapshot& s) {
  // Anchored on the first snapshot placed on the route; VO dead-reckoning keeps the anchor.
  anchored_ = s.phase == ipc::Phase::kReturn && s.placed != 0;
  if (s.vo_ok) {
    last_vo_ok_image_ns_ = s.image_t_ns;
  }
}

}  // namespace homeward::control
