#pragma once
// The return phase's per-frame logic, shared by homeward-perception and homeward-replay: keep
// the localization chain up to date from each VO result. The first live keyframe is placed by
// searching the route (near a hint first: the end of the learn phase, or the checkpoint of a
// return that a restart interrupted); each later live keyframe is localized against the map
// around the chain's trunk, and the frames between dead-reckon on VO.
//
// Localization runs in the localization worker (its own thread in the perception process) and
// its result arrives a few frames after its keyframe: the tracker carries it over to the
// current keyframe through the VO edges since. The return's memory manager keeps the window
// around the trunk resident and loads the vertices ahead in the direction of travel before the
// trunk reaches them.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/localization_chain.hpp"
#include "homeward/perception/localization_worker.hpp"
#include "homeward/perception/map_localizer.hpp"
#include "homeward/perception/pose_graph.hpp"
#include "homeward/perception/return_memory.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {

struct ReturnTrackerConfig {
  LocalizerConfig localizer;
  ChainConfig chain;
  bool background = false;  // localization and loading in their own threads
  // With background: -1, results are applied as they arrive (the process). N >= 0, the bench's
  // deterministic threaded mode: each result is applied exactly N frames after its job was
  // submitted (waiting for the worker if it is not done), and each wish to the loader is
  // waited on, so that a run repeats bit for bit while the threads still do the work.
  int result_latency_frames = -1;
  int prefetch_ahead = 6;  // vertices beyond the localization window, in the direction of travel
  int keep_behind = 2;     // ... and behind it, against a trunk that steps back
};

/// What the last frame's localization result was, if one arrived with it.
struct AppliedLocalization {
  bool arrived = false;
  bool ok = false;
  bool placement = false;  // the route search of the first keyframe (or after a restart)
  int inliers = 0;
  double ms = 0.0;      // the job's time in the worker
  int frames_late = 0;  // frames between its keyframe and now
};

class ReturnTracker {
 public:
  /// graph must outlive the tracker and stays structurally unchanged while it lives; its
  /// resident landmarks move into the tracker's memory manager. map_dir holds the records.
  ReturnTracker(PoseGraph& graph, std::string map_dir, const VoConfig& vo,
                const ReturnTrackerConfig& config = {});
  ~ReturnTracker();

  /// One frame's VO result (with the keyframe VO tracked it against) at time t_ns.
  void on_frame(const VoResult& r, const VisualOdometry& vo, const StereoCamera& calibration,
                int64_t t_ns);

  /// Where the live view probably is: the placement search tries the privileged vertices from
  /// `before` back to `after` ahead of it first, then the rest of the route outwards from it.
  void set_hint(uint64_t vertex, int before, int after);
  /// The return starts where the learn ended: VO's keyframe is the route's last vertex, so the
  /// next frame's pose relative to it is VO's. The chain starts there, dead-reckoned and not
  /// localized, instead of waiting for a placement search. Control gets a path to fly at once:
  /// a GPS loss at cruise speed is braked from the first frame, not after the search (0.2 s, over
  /// a metre, on the bench in real time). The first keyframe's localization then tracks from it.
  void start_at(uint64_t vertex) { start_ = vertex; }

  const LocalizationChain& chain() const { return chain_; }
  const AppliedLocalization& applied() const { return applied_; }
  /// Inliers of the last localization that arrived (0 after a failure).
  int last_inliers() const { return last_inliers_; }
  std::vector<std::string> memory_problems() const { return memory_.problems(); }
  ReturnMemoryStats memory_stats() const { return memory_.stats(); }
  /// Keyframes that went unlocalized because the worker was still busy with an earlier one.
  uint64_t keyframes_skipped() const { return keyframes_skipped_; }

  /// Blocks until the worker and the loader are idle (replay and tests in background mode).
  void wait_idle();

 private:
  void submit(const VisualOdometry& vo, const VoResult& r, const StereoCamera& calibration);
  void apply(const LocalizationResult& result, const Transform& T_leaf_keyframe, int64_t t_ns);
  void prefetch();
  // The worker's result, if there is one to apply this frame (result_latency_frames).
  std::optional<LocalizationResult> take_result();
  std::vector<uint64_t> placement_candidates(std::size_t& near) const;

  PoseGraph& graph_;
  ReturnTrackerConfig config_;
  ReturnMemory memory_;
  LocalizationWorker worker_;
  LocalizationChain chain_;
  std::optional<uint64_t> hint_;
  std::optional<uint64_t> start_;  // start_at's vertex, until the first frame uses it
  int hint_before_ = 0;
  int hint_after_ = 0;
  // Recent live keyframes, each with its pose relative to the current keyframe and that pose's
  // covariance (VO's keyframe edges since, composed): a result for an earlier keyframe is
  // carried over through it, uncertainty included.
  struct RecentKeyframe {
    uint64_t id = 0;
    Transform T_current_kf;
    Matrix6d cov_current_kf = Matrix6d::Zero();  // left perturbation of T_current_kf
    uint64_t frame = 0;                          // the frame count when it was made
  };
  std::deque<RecentKeyframe> keyframes_;
  uint64_t frames_ = 0;
  bool pending_ = false;          // the current keyframe still wants localizing
  uint64_t submitted_frame_ = 0;  // the frame count when the job in flight was submitted
  bool placing_ = false;          // a placement search is in flight
  std::optional<uint64_t> prefetched_trunk_;
  bool towards_start_ = true;               // the return flies the route back to its first vertex
  std::optional<uint64_t> travel_extreme_;  // the furthest trunk in the direction of travel
  AppliedLocalization applied_;
  Matrix6d leaf_covariance_ = Matrix6d::Zero();  // VO's, of this frame against its keyframe
  int last_inliers_ = 0;
  uint64_t keyframes_skipped_ = 0;
};

}  // namespace homeward::perception
