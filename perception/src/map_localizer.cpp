#include "homeward/perception/map_localizer.hpp"

namespace homeward::perception {

LandmarkLookup graph_landmarks(const PoseGraph& graph) {
  return [&graph](uint64_t id) { return graph.vertex(id).landmarks; };
}

StereoLandmarks MapLocalizer::migrate(const PoseGraph& graph, uint64_t trunk, int before, int after,
                                      const LandmarkLookup& lookup, int* missing) const {
  StereoLandmarks out;
  std::vector<cv::Mat> descriptors;
  for (uint64_t id : graph.window(trunk, before, after)) {
    const auto T_trunk_v = graph.chain_transform(trunk, id);
    if (!T_trunk_v) {
      continue;
    }
    const auto landmarks = lookup(id);
    if (!landmarks) {
      if (missing) {
        ++*missing;
      }
      continue;
    }
    const StereoLandmarks& lm = *landmarks;
    const Eigen::Matrix3d& C = T_trunk_v->C();
    for (std::size_t i = 0; i < lm.size(); ++i) {
      out.points.push_back(*T_trunk_v * lm.points[i]);
      out.covariances.push_back(C * lm.covariances[i] * C.transpose());
      out.left_px.push_back(lm.left_px[i]);
      out.right_u.push_back(lm.right_u[i]);
      out.octave.push_back(lm.octave[i]);
      out.from_motion.push_back(lm.stereo(i) ? 0 : 1);
    }
    descriptors.push_back(lm.descriptors);
  }
  if (!descriptors.empty()) {
    cv::vconcat(descriptors, out.descriptors);
  }
  return out;
}

VoResult MapLocalizer::localize(const PoseGraph& graph, uint64_t trunk, const StereoLandmarks& live,
                                const MonoFeatures& live_mono, const StereoCamera& calibration,
                                const Transform& prior, const LandmarkLookup& lookup,
                                int* missing) {
  const StereoLandmarks map =
      migrate(graph, trunk, config_.window_before, config_.window_after, lookup, missing);
  return localize(map, live, live_mono, calibration, prior);
}

VoResult MapLocalizer::localize(const StereoLandmarks& map, const StereoLandmarks& live,
                                const MonoFeatures& live_mono, const StereoCamera& calibration,
                                const Transform& prior) {
  if (map.size() == 0) {
    return VoResult{};
  }
  VoResult r = estimator_.estimate(map, live, live_mono, calibration, prior);
  if (r.ok && r.inliers < config_.min_inliers) {
    r.ok = false;
  }
  return r;
}

}  // namespace homeward::perception
