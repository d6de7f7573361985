#include "homeward/perception/return_tracker.hpp"

#include <algorithm>
#include <set>

#include "homeward/common/clock.hpp"

namespace homeward::perception {

ReturnTracker::ReturnTracker(PoseGraph& graph, std::string map_dir, const VoConfig& vo,
                             const LocalizerConfig& localizer)
    : graph_(graph),
      memory_(graph, std::move(map_dir)),
      localizer_(vo, localizer),
      chain_(graph, ChainConfig{}) {}

void ReturnTracker::keep_around(uint64_t vertex, int radius) {
  std::set<uint64_t> keep;
  for (uint64_t id : graph_.window(vertex, radius, radius)) {
    keep.insert(id);
  }
  memory_.keep_only(keep);
}

void ReturnTracker::on_frame(const VoResult& r, const VisualOdometry& vo,
                             const ipc::StereoCalibration& calibration, int64_t t_ns) {
  const Keyframe& kf = vo.keyframe();
  last_ms_ = 0.0;
  if (!chain_.initialised()) {
    // Where on the route are we? Localise against every vertex and keep the best.
    VoResult best;
    uint64_t best_vertex = 0;
    auto attempt_at = [&](uint64_t id) {
      keep_around(id, 1);
      const auto attempt =
          localizer_.localise(graph_, id, kf.landmarks, kf.mono, calibration, Transform());
      if (attempt.ok && attempt.inliers > best.inliers) {
        best = attempt;
        best_vertex = id;
      }
    };
    if (hint_ && graph_.has_vertex(*hint_)) {
      for (uint64_t id : graph_.window(*hint_, 4, 0)) {
        attempt_at(id);
      }
    }
    if (!best.ok) {
      for (const auto& [id, vertex] : graph_.vertices()) {
        attempt_at(id);
      }
    }
    if (best.ok) {
      // The keyframe was localised; the frame is r.T_frame_keyframe from it.
      chain_.initialise(best_vertex, best.T_frame_keyframe, t_ns);
      chain_.update_leaf(r.new_keyframe ? Transform() : r.T_frame_keyframe, t_ns);
      last_inliers_ = best.inliers;
    }
    return;
  }
  if (!r.new_keyframe) {
    chain_.update_leaf(r.T_frame_keyframe, t_ns);
    return;
  }
  chain_.new_twig(vo.last_keyframe_edge());
  chain_.update_leaf(Transform(), t_ns);
  keep_around(chain_.trunk(),
              std::max(localizer_.config().window_before, localizer_.config().window_after) + 2);
  const uint64_t trunk = chain_.trunk();
  const int64_t t0 = monotonic_now_ns();
  const auto loc =
      localizer_.localise(graph_, trunk, kf.landmarks, kf.mono, calibration, chain_.T_leaf_trunk());
  last_ms_ = static_cast<double>(monotonic_now_ns() - t0) / 1e6;
  if (loc.ok) {
    chain_.localised(trunk, loc.T_frame_keyframe, loc.covariance);
    chain_.update_leaf(Transform(), t_ns);
    last_inliers_ = loc.inliers;
  } else {
    chain_.localisation_failed();
    last_inliers_ = 0;
  }
}

}  // namespace homeward::perception
