#pragma once
// Stereo visual odometry, frame to keyframe (Warren et al. 2019, IV-A, with ORB on the CPU in
// place of GPU SURF and STEAM): every frame's stereo landmarks (stereo_front_end.hpp) are
// matched to the last keyframe's by descriptor, each looked for near where the motion prior
// projects it; MLESAC over minimal sets of 3 landmark correspondences gives the relative
// transform and the inliers; Levenberg-Marquardt on SE(3) refines the pose against the
// keyframe's landmarks (held fixed) under a robust loss. A frame becomes a keyframe when the
// inliers drop below a minimum or the motion since the keyframe exceeds a translation or
// rotation threshold.

#include <cstdint>
#include <memory>
#include <optional>
#include <random>

#include "homeward/common/config.hpp"
#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/ipc/stereo_frame.hpp"
#include "homeward/perception/descriptor_matching.hpp"
#include "homeward/perception/features.hpp"
#include "homeward/perception/mlesac.hpp"
#include "homeward/perception/motion_triangulation.hpp"
#include "homeward/perception/pose_refiner.hpp"
#include "homeward/perception/stereo_front_end.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {

using MatchPairs = std::vector<std::pair<int, int>>;  // (reference index, current index)

struct VoConfig {
  FeatureConfig features;
  StereoConfig stereo;
  MlesacConfig mlesac;
  RefineConfig refine;
  MotionTriangulationConfig motion;
  bool triangulate_from_motion = true;  // far landmarks across keyframes
  double match_ratio = 0.8;
  int max_match_distance = 64;
  // Frame to keyframe: a reference landmark is looked for within this radius of where the
  // motion prior projects it (0: against every feature).
  double match_radius_px = 40.0;
  int min_inliers = 25;            // fewer: the frame's VO failed
  int keyframe_min_inliers = 120;  // fewer: make this frame a keyframe
  double keyframe_translation_m = 1.0;
  double keyframe_rotation_rad = 0.17;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// A keyframe's data, as the pose graph stores it.
struct Keyframe {
  uint64_t id = 0;
  int64_t t_ns = 0;
  StereoLandmarks landmarks;
  /// Landmark pairs (index in the previous keyframe, index in this one) that VO found
  /// consistent: the tracks the windowed refinement joins.
  std::vector<std::pair<int, int>> matches_to_previous;
  /// Left features without a stereo partner, for triangulation from motion with the next.
  MonoFeatures mono;
};

/// Where a frame's VO time goes, stage by stage (wall time on the frame thread, ms).
struct VoTiming {
  double extraction_left_ms = 0.0;   // keypoints and descriptors, left image
  double extraction_right_ms = 0.0;  // right image
  double stereo_ms = 0.0;            // left-right matching and triangulation
  double matching_ms = 0.0;          // frame to keyframe (3D and left-only)
  double mlesac_ms = 0.0;            // the robust 3D-3D hypothesis
  double refinement_ms = 0.0;        // the pose's reprojection refinement and covariance
  double keyframe_ms = 0.0;          // a new keyframe: triangulation from motion, bookkeeping
  double extraction_ms() const { return extraction_left_ms + extraction_right_ms; }
  double estimation_ms() const { return mlesac_ms + refinement_ms; }
  double total_ms() const {
    return extraction_ms() + stereo_ms + matching_ms + estimation_ms() + keyframe_ms;
  }
};

struct VoResult {
  bool ok = false;             // the motion estimate is from vision (else dead-reckoned)
  bool new_keyframe = false;   // this frame became a keyframe
  Transform T_frame_keyframe;  // the frame relative to the keyframe it was tracked against
  Matrix6d covariance = Matrix6d::Identity();
  int landmarks = 0;
  int matches = 0;
  int inliers = 0;
  int mono_inliers = 0;      // of which seen in the left image only
  int motion_landmarks = 0;  // triangulated from motion when this frame became a keyframe
  /// (reference index, current stereo landmark index) of the 3D matches consistent with the
  /// estimate.
  std::vector<std::pair<int, int>> inlier_pairs;
  VoTiming timing;
};

class VisualOdometry {
 public:
  explicit VisualOdometry(const VoConfig& config);

  /// Processes one rectified pair. The first frame becomes the first keyframe.
  VoResult process(const ipc::StereoFrame& frame);

  /// The keyframe the last frame was tracked against (or that it became); has_keyframe first.
  const Keyframe& keyframe() const { return *keyframe_; }
  bool has_keyframe() const { return keyframe_ != nullptr; }
  /// The id the next keyframe gets: a map that continues after a restart goes on from the
  /// stored map's last id + 1, so that ids never repeat within a map.
  void set_next_keyframe_id(uint64_t id) { next_id_ = id; }
  /// A new map begins: the next frame becomes a keyframe with no edge to the last one, and the
  /// motion prior starts from rest. Keyframe ids go on (they never repeat in a process).
  void restart() {
    keyframe_.reset();
    last_T_frame_keyframe_ = Transform();
    velocity_ = Vector6d::Zero();
    last_frame_t_ns_ = -1;
  }
  /// The motion prior for a frame taken at t_ns: the last estimate against the keyframe, moved
  /// on at the last measured velocity for the time since the last frame (not one frame's worth:
  /// after a camera drop or skipped duplicates the features are that much further on).
  Transform prior_at(int64_t t_ns) const;
  /// When process() made a new keyframe: the edge from the previous keyframe, as
  /// T_new_previous, and its covariance.
  const Transform& last_keyframe_edge() const { return edge_T_new_prev_; }
  const Matrix6d& last_keyframe_edge_covariance() const { return edge_cov_; }

  /// Landmarks of a frame, with timing: extraction and stereo matching; the left features
  /// without a stereo partner go to mono.
  StereoLandmarks landmarks_of(const ipc::StereoFrame& frame, VoTiming& timing,
                               MonoFeatures* mono = nullptr);
  /// Frame-to-reference estimation: matching (3D to the current stereo landmarks, 2D to its
  /// left-only features), MLESAC on the 3D matches, refinement on all.
  VoResult estimate(const StereoLandmarks& reference, const StereoLandmarks& current,
                    const MonoFeatures& current_mono, const StereoCamera& calibration,
                    const Transform& prior);

 private:
  // 3D matches to the current stereo landmarks, and 2D ones to its left-only features.
  std::pair<MatchPairs, MatchPairs> match_to_reference(const StereoLandmarks& reference,
                                                       const StereoLandmarks& current,
                                                       const MonoFeatures& current_mono,
                                                       const StereoCamera& calibration,
                                                       const Transform& prior) const;

  VoConfig config_;
  std::unique_ptr<StereoFrontEnd> front_end_;
  std::unique_ptr<Keyframe> keyframe_;
  uint64_t next_id_ = 0;
  Transform last_T_frame_keyframe_;
  // The last frame-to-frame motion per second, xi = log(T_now_last) / dt ([rho; phi]), for the
  // prior of the next frame and the dead-reckoning after a failure.
  Vector6d velocity_ = Vector6d::Zero();
  int64_t last_frame_t_ns_ = -1;
  Transform edge_T_new_prev_;
  Matrix6d edge_cov_ = Matrix6d::Identity();
  std::mt19937 rng_{42};
};

}  // namespace homeward::perception
