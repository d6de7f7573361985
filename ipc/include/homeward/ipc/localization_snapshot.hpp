#pragma once
// Perception to control, every frame: where the live view (leaf) is relative to the learned
// route (trunk), and the next stretch of the route, so control can follow the path without the
// pose graph.

#include <cstdint>

#include "homeward/ipc/pose_msg.hpp"

namespace homeward::ipc {

enum class Phase : uint8_t { kIdle = 0, kLearn, kReturn };

/// A privileged vertex ahead along the direction of travel, in the trunk frame, and the speed
/// the learn flew the stretch that ends at it (towards the route's start): its length over the
/// time between its vertices. 0 where the map cannot say.
struct WindowVertex {
  uint64_t id = 0;
  PoseMsg T_trunk_vertex;
  double learned_speed_mps = 0.0;
};

struct LocalizationSnapshot {
  // v2: map_vertex_count; v3: map_on_disk, placed; v4: map_vertices_durable, map_storage_failed;
  // v5: the window's learned_speed_mps
  static constexpr uint16_t kVersion = 5;
  static constexpr uint32_t kMaxWindow = 16;

  uint16_t version = kVersion;
  Phase phase = Phase::kIdle;
  bool vo_ok = false;
  bool localized = false;  // the last keyframe localized against the map (else dead-reckoning)
  // The keyframe localization this frame triggered: 0 none, 1 succeeded, 2 failed. (It was
  // the first reserved byte, always 0, so readers built before it see "none".)
  uint8_t localization_attempt = 0;
  // 1: map_dir holds a stored map (perception idle in a restarted process has none in memory
  // yet, and loads it when control decides to return).
  uint8_t map_on_disk = 0;
  // 1: the return's chain is placed on the route (its first localization succeeded): trunk,
  // T_leaf_trunk and the window mean something. Before it, control flies no path (level, no yaw).
  uint8_t placed = 0;
  uint32_t window_count = 0;
  uint64_t sequence = 0;
  int64_t image_t_ns = 0;    // capture time of the frame this snapshot describes
  int64_t publish_t_ns = 0;  // when perception published it
  PoseMsg T_leaf_trunk;
  // Covariance of T_leaf_trunk, 6x6 row-major, on a left perturbation xi = [rho; phi].
  double covariance[36] = {};
  uint64_t trunk_vertex_id = 0;
  WindowVertex window[kMaxWindow];
  double leaf_velocity_in_trunk_mps[3] = {0.0, 0.0, 0.0};
  uint32_t vo_inliers = 0;
  uint32_t localization_inliers = 0;
  uint32_t consecutive_failures = 0;  // localization failures since the last success
  uint32_t map_vertex_count = 0;      // vertices in perception's map: 0, no route to fly home on
  PoseMsg T_sensor_vehicle_leaf;
  PoseMsg T_sensor_vehicle_trunk;
  double distance_to_start_m = 0.0;  // along the route, from the trunk to its first vertex
  // Of map_vertex_count, those on the disk (would survive a power cut); and 1 once a map record
  // could not be written (a full disk, an I/O error): the map goes on in memory.
  uint32_t map_vertices_durable = 0;
  uint8_t map_storage_failed = 0;
  uint8_t reserved[3] = {};
};

}  // namespace homeward::ipc
