#pragma once
// The pose graph of VT&R (Furgale and Barfoot 2010; VT&R3's pose_graph): vertices are
// keyframes with their landmarks, edges relative transforms T_to_from with covariance. Every
// vertex and edge of the learn phase is privileged: the privileged path is the route to
// repeat. Vertex landmarks can be evicted from memory and loaded again from the map store, so
// that memory stays flat however long the route is.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "homeward/common/se3.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {

enum class EdgeType : uint8_t { kTemporal = 0, kSpatial = 1 };

/// Where a vertex's record lies in the store, to load its landmarks again after eviction.
struct RecordLocation {
  uint32_t segment = 0;
  uint64_t offset = 0;
  bool valid = false;
};

struct Vertex {
  uint64_t id = 0;
  int64_t t_ns = 0;
  Transform T_sensor_vehicle;
  /// The vehicle in the autopilot's local frame (GPS-aided navigation), when it had one.
  std::optional<Transform> T_local_vehicle;
  bool privileged = true;
  std::size_t landmark_count = 0;
  std::shared_ptr<const StereoLandmarks> landmarks;  // null while evicted
  RecordLocation location;
};

struct Edge {
  uint64_t from = 0;
  uint64_t to = 0;
  Transform T_to_from;
  Matrix6d covariance = Matrix6d::Identity();
  bool privileged = true;
  EdgeType type = EdgeType::kTemporal;
};

class PoseGraph {
 public:
  void add_vertex(Vertex v);
  /// Adds an edge; one between the same vertices replaces the earlier (a refined estimate).
  void add_edge(const Edge& e);

  bool has_vertex(uint64_t id) const { return vertices_.count(id) != 0; }
  const Vertex& vertex(uint64_t id) const;
  Vertex& vertex(uint64_t id);
  /// The temporal edge between two neighbours, either direction, as T_to_from.
  std::optional<Transform> transform(uint64_t to, uint64_t from) const;
  const Edge* edge(uint64_t from, uint64_t to) const;

  /// Along the privileged temporal chain.
  std::optional<uint64_t> next_privileged(uint64_t id) const;
  std::optional<uint64_t> previous_privileged(uint64_t id) const;
  /// The privileged vertices from `before` steps back to `after` steps ahead of id, in order.
  std::vector<uint64_t> window(uint64_t id, int before, int after) const;
  /// T_a_b through the privileged chain between two of its vertices.
  std::optional<Transform> chain_transform(uint64_t a, uint64_t b) const;

  std::size_t vertex_count() const { return vertices_.size(); }
  std::size_t edge_count() const { return edges_.size(); }
  std::size_t resident_landmark_vertices() const;
  const std::map<uint64_t, Vertex>& vertices() const { return vertices_; }
  const std::vector<Edge>& edges() const { return edges_; }

 private:
  std::map<uint64_t, Vertex> vertices_;
  std::vector<Edge> edges_;
  std::map<uint64_t, std::size_t> next_edge_;  // from -> index of the privileged edge to next
  std::map<uint64_t, std::size_t> prev_edge_;  // to -> index of the privileged edge from prev
  std::map<std::pair<uint64_t, uint64_t>, std::size_t> other_edges_;  // (from, to) -> index
};

}  // namespace homeward::perception
