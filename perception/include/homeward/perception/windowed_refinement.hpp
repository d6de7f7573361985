#pragma once
// Windowed refinement after each keyframe (Warren et al. 2019, IV-A: "windowed bundle
// adjustment"): a bundle adjustment (bundle_adjustment.hpp) of the last keyframes and the landmarks
// they share, the oldest pose fixed, with the stereo reprojection error of every observation under
// a robust loss. Landmarks are joined into tracks through the VO inliers that linked each keyframe
// to the one before it; keyframe steps without enough shared landmarks (a VO failure) keep their VO
// estimate as a prior, so the window never floats. The refined relative transforms replace the VO
// edges. Runs in its own thread; results are picked up by the owner.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/common/se3.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/bundle_adjustment.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {

struct WindowConfig {
  // schur: the hand-written Levenberg-Marquardt (bundle_adjustment.hpp); ceres: Ceres, the
  // reference (ceres_reference.hpp), where the build has it.
  std::string solver = "schur";
  int window = 8;  // keyframes, the paper's 5-10
  int max_iterations = 8;
  double cauchy_scale = 2.0;
  double pixel_sigma_px = 0.7;
  int min_shared_landmarks = 12;  // fewer between two keyframes: keep the VO edge as a prior
  // Refine after every Nth keyframe: each step still lies in window / N refined windows, and the
  // thread's CPU falls N-fold (KITTI at 10 Hz makes every frame a keyframe).
  int every_keyframes = 3;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct WindowKeyframe {
  uint64_t id = 0;
  std::shared_ptr<const StereoLandmarks> landmarks;
  /// Landmark pairs (index in the previous keyframe, index in this one) that VO matched.
  std::vector<std::pair<int, int>> matches_to_previous;
  /// T_this_previous from VO, and its covariance (unused for the first).
  Transform T_this_previous;
  Matrix6d covariance = Matrix6d::Identity();
};

struct RefinedEdge {
  uint64_t from = 0;
  uint64_t to = 0;
  Transform T_to_from;
};

struct WindowResult {
  std::vector<RefinedEdge> edges;
  int tracks = 0;
  int observations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double time_ms = 0.0;
  double cpu_ms = 0.0;  // the refinement thread's CPU time for it
};

/// The bundle adjustment problem of a window (oldest first): the poses chained from the VO
/// edges, the landmarks seen by at least two keyframes as tracks, and a prior on each step with
/// fewer than min_shared_landmarks shared landmarks.
BundleProblem window_problem(const std::vector<WindowKeyframe>& window, const WindowConfig& config);

/// One bundle adjustment over the window (oldest first) by config.solver. Pure: no threads.
WindowResult refine_window(const std::vector<WindowKeyframe>& window,
                           const StereoCamera& calibration, const WindowConfig& config);

class WindowedRefiner {
 public:
  WindowedRefiner(const WindowConfig& config, const StereoCamera& calibration);
  ~WindowedRefiner();
  WindowedRefiner(const WindowedRefiner&) = delete;
  WindowedRefiner& operator=(const WindowedRefiner&) = delete;

  /// Adds a keyframe; the window of the last `window` keyframes is refined in the thread.
  void add_keyframe(WindowKeyframe keyframe);
  /// A finished refinement, if any (oldest first).
  std::optional<WindowResult> take_result();
  /// Queues the window now if keyframes were added since the last one was (the end of a learn).
  void refine_pending();
  /// Waits until every queued refinement has finished.
  void drain();

 private:
  void run();
  void queue_window();
  WindowConfig config_;
  StereoCamera calibration_;
  std::deque<WindowKeyframe> window_;
  int unrefined_ = 0;  // keyframes added since the last window was queued
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::vector<WindowKeyframe>> jobs_;
  std::deque<WindowResult> results_;
  bool busy_ = false;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace homeward::perception
