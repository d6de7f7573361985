#pragma once
// Localization of live keyframes against the learned map in its own thread (issue #5, item 2),
// so that the frame thread goes on with VO and publishes a snapshot every frame while a
// keyframe is matched against the map (tens of milliseconds) or the whole route is searched
// after a restart (seconds).
//
// One job at a time: the frame thread submits a keyframe when the worker is idle and takes the
// result on a later frame; the result is relative to the keyframe it was computed for, and the
// caller carries it over to its current keyframe with the VO edges since.
//
// Two kinds of job:
//   kTrack  the keyframe against the window around the chain's trunk, from the chain's prior;
//   kPlace  where on the route is the keyframe? The candidates are tried in the order given:
//           the first `near` of them (around a hint) all, keeping the best; then the rest, until
//           one localizes strongly, whose neighbours are tried too.
//
// background = false runs each job inside submit(), for the bench's deterministic lockstep
// mode and for replay.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/map_localizer.hpp"
#include "homeward/perception/return_memory.hpp"

namespace homeward::perception {

struct LocalizationJob {
  enum class Kind : uint8_t { kTrack, kPlace };
  Kind kind = Kind::kTrack;
  uint64_t twig = 0;  // the live keyframe's id
  StereoLandmarks landmarks;
  MonoFeatures mono;
  StereoCamera calibration;
  // kTrack
  uint64_t trunk = 0;
  Transform prior_T_twig_trunk;
  // kPlace
  std::vector<uint64_t> candidates;
  std::size_t near = 0;  // how many of the candidates are all tried
};

struct LocalizationResult {
  LocalizationJob::Kind kind = LocalizationJob::Kind::kTrack;
  uint64_t twig = 0;
  bool ok = false;
  uint64_t vertex = 0;  // the privileged vertex it is localized against (the branch)
  Transform T_twig_vertex;
  Matrix6d covariance = Matrix6d::Identity();
  int inliers = 0;
  double ms = 0.0;         // the job's time in the worker
  int vertices_tried = 0;  // kPlace
};

class LocalizationWorker {
 public:
  LocalizationWorker(const PoseGraph& graph, ReturnMemory& memory, const VoConfig& vo,
                     const LocalizerConfig& config, bool background);
  ~LocalizationWorker();
  LocalizationWorker(const LocalizationWorker&) = delete;
  LocalizationWorker& operator=(const LocalizationWorker&) = delete;

  /// No job running and no result waiting to be taken.
  bool idle() const;
  /// Requires idle(). Inline mode: the result is ready when this returns.
  void submit(LocalizationJob job);
  /// The finished job's result, once.
  std::optional<LocalizationResult> take();
  /// Blocks until the job in flight is done (tests).
  void wait();

  const LocalizerConfig& config() const { return localizer_.config(); }

 private:
  void thread_main();
  LocalizationResult run(const LocalizationJob& job);
  LocalizationResult track(const LocalizationJob& job);
  LocalizationResult place(const LocalizationJob& job);

  const PoseGraph& graph_;
  ReturnMemory& memory_;
  MapLocalizer localizer_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  std::optional<LocalizationJob> job_;
  std::optional<LocalizationResult> result_;
  bool running_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace homeward::perception
