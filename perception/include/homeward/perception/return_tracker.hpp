#pragma once
// The return phase's per-frame logic, shared by homeward-perception and homeward-replay: keep
// the localisation chain up to date from each VO result. The first live keyframe is placed by
// localising it against every vertex of the route (also after a restart); each later live
// keyframe is localised against the map around the chain's trunk, and the frames between
// dead-reckon on VO. The memory manager keeps the landmarks around the trunk resident.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "homeward/perception/localization_chain.hpp"
#include "homeward/perception/map_localizer.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/pose_graph.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {

class ReturnTracker {
 public:
  /// graph must outlive the tracker; map_dir is where its landmarks are stored.
  ReturnTracker(PoseGraph& graph, std::string map_dir, const VoConfig& vo,
                const LocalizerConfig& localizer = {});

  /// One frame's VO result (with the keyframe VO tracked it against) at time t_ns.
  void on_frame(const VoResult& r, const VisualOdometry& vo,
                const ipc::StereoCalibration& calibration, int64_t t_ns);

  /// Where the live view probably is (the last learned vertex, when the return follows the
  /// learn phase without a restart): the first placement tries its neighbourhood before
  /// searching the whole route.
  void set_hint(uint64_t vertex) { hint_ = vertex; }

  const std::vector<std::string>& memory_problems() const { return memory_.problems(); }
  const LocalizationChain& chain() const { return chain_; }
  int last_inliers() const { return last_inliers_; }
  /// Time of the last keyframe localisation (migration, matching, estimation), ms; 0 if none.
  double last_localisation_ms() const { return last_ms_; }

 private:
  void keep_around(uint64_t vertex, int radius);
  PoseGraph& graph_;
  MemoryManager memory_;
  MapLocalizer localizer_;
  LocalizationChain chain_;
  std::optional<uint64_t> hint_;
  int last_inliers_ = 0;
  double last_ms_ = 0.0;
};

}  // namespace homeward::perception
