#pragma once
// Localization of a live keyframe against the learned map (Warren et al. 2019, IV-B): the
// landmarks of a window of privileged vertices around the trunk are migrated into the trunk
// frame through the privileged edges, the live keyframe's features are matched against all of
// them, and the same MLESAC and pose refinement as VO estimate T_live_trunk with its inliers
// and covariance.

#include <cstdint>
#include <functional>
#include <memory>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/pose_graph.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {

struct LocalizerConfig {
  int window_before = 3;  // privileged vertices on either side of the trunk
  int window_after = 3;
  int min_inliers = 20;
};

/// Where a vertex's landmarks come from: the return's memory manager, or the graph itself.
/// Null: not resident, the vertex is left out of the window.
using LandmarkLookup = std::function<std::shared_ptr<const StereoLandmarks>(uint64_t)>;

/// The lookup that reads the landmarks held in the graph's vertices.
LandmarkLookup graph_landmarks(const PoseGraph& graph);

class MapLocalizer {
 public:
  MapLocalizer(const VoConfig& vo, const LocalizerConfig& config)
      : config_(config), estimator_(vo) {}

  /// The landmarks of the privileged vertices from `before` back to `after` ahead of the trunk,
  /// in the trunk frame. Vertices the lookup does not have are skipped and counted in missing
  /// (the memory manager should have loaded them ahead).
  StereoLandmarks migrate(const PoseGraph& graph, uint64_t trunk, int before, int after,
                          const LandmarkLookup& lookup, int* missing = nullptr) const;

  /// T_live_trunk for the live keyframe, from a prior (the chain's estimate), against the
  /// configured window around the trunk.
  VoResult localize(const PoseGraph& graph, uint64_t trunk, const StereoLandmarks& live,
                    const MonoFeatures& live_mono, const StereoCamera& calibration,
                    const Transform& prior_T_live_trunk, const LandmarkLookup& lookup,
                    int* missing = nullptr);
  /// The same against an explicit window (the placement search's narrow one).
  VoResult localize(const StereoLandmarks& map, const StereoLandmarks& live,
                    const MonoFeatures& live_mono, const StereoCamera& calibration,
                    const Transform& prior_T_live_trunk);

  const LocalizerConfig& config() const { return config_; }

 private:
  LocalizerConfig config_;
  VisualOdometry estimator_;  // its matching and estimation, not its keyframes
};

}  // namespace homeward::perception
