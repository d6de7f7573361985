#include "homeward/perception/map_localizer.hpp"

namespace homeward::perception {

StereoLandmarks MapLocalizer::migrate(const PoseGraph& graph, uint64_t trunk) const {
  StereoLandmarks out;
  std::vector<cv::Mat> descriptors;
  for (uint64_t id : graph.window(trunk, config_.window_before, config_.window_after)) {
    const Vertex& v = graph.vertex(id);
    const auto T_trunk_v = graph.chain_transform(trunk, id);
    if (!v.landmarks || !T_trunk_v) {
      continue;
    }
    const StereoLandmarks& lm = *v.landmarks;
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

VoResult MapLocalizer::localise(const PoseGraph& graph, uint64_t trunk, const StereoLandmarks& live,
                                const MonoFeatures& live_mono,
                                const ipc::StereoCalibration& calibration, const Transform& prior) {
  const StereoLandmarks map = migrate(graph, trunk);
  VoResult r = estimator_.estimate(map, live, live_mono, calibration, prior);
  if (r.ok && r.inliers < config_.min_inliers) {
    r.ok = false;
  }
  return r;
}

}  // namespace homeward::perception
