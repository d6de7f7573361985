#include "homeward/perception/pose_graph.hpp"

#include <stdexcept>

namespace homeward::perception {

void PoseGraph::add_vertex(Vertex v) {
  const uint64_t id = v.id;
  vertices_[id] = std::move(v);
}

void PoseGraph::add_edge(const Edge& e) {
  if (!has_vertex(e.from) || !has_vertex(e.to)) {
    throw std::invalid_argument("edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) +
                                " joins a vertex the graph does not have");
  }
  // A refined estimate replaces the edge it refines (found in O(log n) along the chain).
  if (const Edge* existing = edge(e.from, e.to)) {
    edges_[static_cast<std::size_t>(existing - edges_.data())] = e;
    return;
  }
  edges_.push_back(e);
  if (e.privileged && e.type == EdgeType::kTemporal) {
    next_edge_[e.from] = edges_.size() - 1;
    prev_edge_[e.to] = edges_.size() - 1;
  } else {
    other_edges_[{e.from, e.to}] = edges_.size() - 1;
  }
}

const Vertex& PoseGraph::vertex(uint64_t id) const {
  const auto it = vertices_.find(id);
  if (it == vertices_.end()) {
    throw std::out_of_range("no vertex " + std::to_string(id) + " in the pose graph");
  }
  return it->second;
}

Vertex& PoseGraph::vertex(uint64_t id) {
  return const_cast<Vertex&>(static_cast<const PoseGraph*>(this)->vertex(id));
}

const Edge* PoseGraph::edge(uint64_t from, uint64_t to) const {
  // O(log n) whichever kind: the privileged chain by either end, the rest by (from, to).
  const auto it = next_edge_.find(from);
  if (it != next_edge_.end() && edges_[it->second].to == to) {
    return &edges_[it->second];
  }
  const auto other = other_edges_.find({from, to});
  return other != other_edges_.end() ? &edges_[other->second] : nullptr;
}

std::optional<Transform> PoseGraph::transform(uint64_t to, uint64_t from) const {
  if (const Edge* e = edge(from, to)) {
    return e->T_to_from;
  }
  if (const Edge* e = edge(to, from)) {
    return e->T_to_from.inverse();
  }
  return std::nullopt;
}

std::optional<uint64_t> PoseGraph::next_privileged(uint64_t id) const {
  const auto it = next_edge_.find(id);
  if (it == next_edge_.end()) {
    return std::nullopt;
  }
  return edges_[it->second].to;
}

std::optional<uint64_t> PoseGraph::previous_privileged(uint64_t id) const {
  const auto it = prev_edge_.find(id);
  if (it == prev_edge_.end()) {
    return std::nullopt;
  }
  return edges_[it->second].from;
}

std::vector<uint64_t> PoseGraph::window(uint64_t id, int before, int after) const {
  std::vector<uint64_t> back;
  uint64_t cur = id;
  for (int i = 0; i < before; ++i) {
    const auto p = previous_privileged(cur);
    if (!p) {
      break;
    }
    back.push_back(*p);
    cur = *p;
  }
  std::vector<uint64_t> out(back.rbegin(), back.rend());
  out.push_back(id);
  cur = id;
  for (int i = 0; i < after; ++i) {
    const auto n = next_privileged(cur);
    if (!n) {
      break;
    }
    out.push_back(*n);
    cur = *n;
  }
  return out;
}

std::optional<Transform> PoseGraph::chain_transform(uint64_t a, uint64_t b) const {
  // Walk from b both ways at once, one step each in turn: O(steps from b to a) whichever side a
  // is on. (Trying one direction to its end first made every call for a vertex behind b cost
  // the rest of the route: 4 ms a frame on a 2 km map, at the near end.)
  struct Walk {
    bool forward;
    uint64_t cur;
    Transform T_cur_b;  // T_current_b
    bool open = true;
  };
  if (a == b) {
    return Transform();
  }
  Walk walks[2] = {{true, b, Transform()}, {false, b, Transform()}};
  // At most one step per vertex each way, so that a malformed chain (a cycle) still ends.
  for (std::size_t steps = 0; steps < vertices_.size() && (walks[0].open || walks[1].open);
       ++steps) {
    for (Walk& w : walks) {
      if (!w.open) {
        continue;
      }
      const auto next = w.forward ? next_privileged(w.cur) : previous_privileged(w.cur);
      const auto T_next_cur = next ? transform(*next, w.cur) : std::nullopt;
      if (!T_next_cur) {
        w.open = false;
        continue;
      }
      w.T_cur_b = *T_next_cur * w.T_cur_b;
      w.cur = *next;
      if (w.cur == a) {
        return w.T_cur_b;
      }
    }
  }
  return std::nullopt;
}

std::size_t PoseGraph::resident_landmark_vertices() const {
  std::size_t n = 0;
  for (const auto& [id, v] : vertices_) {
    n += v.landmarks != nullptr;
  }
  return n;
}

}  // namespace homeward::perception
