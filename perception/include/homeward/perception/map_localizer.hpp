#pragma once
// Localisation of a live keyframe against the learned map (Warren et al. 2019, IV-B): the
// landmarks of a window of privileged vertices around the trunk are migrated into the trunk
// frame through the privileged edges, the live keyframe's features are matched against all of
// them, and the same MLESAC and Ceres refinement as VO estimate T_live_trunk with its inliers
// and covariance.

#include <cstdint>

#include "homeward/perception/pose_graph.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {

struct LocalizerConfig {
  int window_before = 3;  // privileged vertices on either side of the trunk
  int window_after = 3;
  int min_inliers = 20;
};

class MapLocalizer {
 public:
  MapLocalizer(const VoConfig& vo, const LocalizerConfig& config)
      : config_(config), estimator_(vo) {}

  /// The window's landmarks in the trunk frame (vertices whose landmarks are not resident are
  /// skipped: the memory manager loads them ahead).
  StereoLandmarks migrate(const PoseGraph& graph, uint64_t trunk) const;

  /// T_live_trunk for the live keyframe, from a prior (the chain's estimate).
  VoResult localise(const PoseGraph& graph, uint64_t trunk, const StereoLandmarks& live,
                    const MonoFeatures& live_mono, const ipc::StereoCalibration& calibration,
                    const Transform& prior_T_live_trunk);

  const LocalizerConfig& config() const { return config_; }

 private:
  LocalizerConfig config_;
  VisualOdometry estimator_;  // its matching and estimation, not its keyframes
};

}  // namespace homeward::perception
