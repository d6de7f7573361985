#include "homeward/hil/mission_recording.hpp"

#include <Eigen/Geometry>
#include <cstdio>

#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/map_store.hpp"

namespace homeward::hil {

void record_transition(MissionRecord& record, double t_s, control::State from, control::State to,
                       control::Cause cause) {
  record.transitions.push_back(TransitionRecord{t_s, control::to_string(from),
                                                control::to_string(to), control::to_string(cause)});
  std::printf("[%7.2f s] control: %s -> %s: %s\n", t_s, control::to_string(from),
              control::to_string(to), control::to_string(cause));
}

void record_localization(TickSample& sample, const ipc::LocalizationSnapshot& snapshot) {
  const Transform T_leaf_trunk = ipc::from_msg(snapshot.T_leaf_trunk);
  sample.trunk = snapshot.trunk_vertex_id;
  sample.p_leaf_in_trunk = T_leaf_trunk.inverse().r();
  const Eigen::Quaterniond q = T_leaf_trunk.quaternion();
  sample.q_leaf_trunk = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  sample.localized = snapshot.localized;
}

namespace {

// The map's route over the path flown in LEARN (horizontal), < 0 when nothing was learned.
double map_coverage(const perception::PoseGraph& map, const std::vector<Eigen::Vector3d>& path) {
  double flown = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    flown += (path[i] - path[i - 1]).head<2>().norm();
  }
  if (flown <= 0.0 || map.vertex_count() == 0) {
    return flown <= 0.0 ? -1.0 : 0.0;
  }
  uint64_t id = map.vertices().begin()->first;
  double along = 0.0;
  while (const auto next = map.next_privileged(id)) {
    along += map.transform(*next, id).value_or(Transform()).translation_norm();
    id = *next;
  }
  return along / flown;
}

}  // namespace

void conclude_mission(const MissionJudge& judge, const std::string& map_dir,
                      double altitude_offset_m, FaultInjector& faults, MissionRecord& record) {
  record.result = judge.result();
  set_home_error(record, judge.hover_positions(), altitude_offset_m);
  perception::PoseGraph check;
  const auto loaded = perception::MapStore::load(map_dir, check, false);
  faults.finish(record.result, loaded.problems.empty() && check.vertex_count() > 0,
                map_coverage(check, record.learned_path));
  for (const auto& p : loaded.problems) {
    std::printf("mission: map check: %s\n", p.c_str());
  }
  record.faults = faults.records();
}

}  // namespace homeward::hil
