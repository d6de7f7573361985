#include "homeward/perception/return_tracker.hpp"

#include <algorithm>
#include <cstdlib>

namespace homeward::perception {

namespace {

constexpr std::size_t kKeyframeMemory = 64;  // results older than this are dropped
constexpr uint64_t kTurnVertices = 3;        // see prefetch()

}  // namespace

ReturnTracker::ReturnTracker(PoseGraph& graph, std::string map_dir, const VoConfig& vo,
                             const ReturnTrackerConfig& config)
    : graph_(graph),
      config_(config),
      memory_(graph, std::move(map_dir), config.background),
      worker_(graph, memory_, vo, config.localizer, config.background),
      chain_(graph, config.chain) {}

ReturnTracker::~ReturnTracker() = default;

void ReturnTracker::set_hint(uint64_t vertex, int before, int after) {
  hint_ = vertex;
  hint_before_ = before;
  hint_after_ = after;
}

void ReturnTracker::wait_idle() {
  worker_.wait();
  memory_.wait_idle();
}

std::vector<uint64_t> ReturnTracker::placement_candidates(std::size_t& near) const {
  std::vector<uint64_t> all;
  for (const auto& [id, v] : graph_.vertices()) {
    if (v.privileged) {
      all.push_back(id);
    }
  }
  near = 0;
  std::vector<uint64_t> out;
  long index = 0;
  if (hint_ && graph_.has_vertex(*hint_)) {
    out = graph_.window(*hint_, hint_before_, hint_after_);
    near = out.size();
    index = static_cast<long>(std::lower_bound(all.begin(), all.end(), *hint_) - all.begin());
  }
  // Then the rest of the route outwards from the hint (from the start without one), coarse to
  // fine: each candidate is tried against its neighbours too, so every kPlacementStride-th
  // vertex covers the whole route at a third of the cost, and the rest come after.
  constexpr long kPlacementStride = 3;
  std::vector<std::pair<long, uint64_t>> rest;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (std::find(out.begin(), out.end(), all[i]) == out.end()) {
      const long distance = std::labs(static_cast<long>(i) - index);
      const bool coarse = distance % kPlacementStride == 0;
      rest.emplace_back((coarse ? 0 : static_cast<long>(all.size())) + distance, all[i]);
    }
  }
  std::stable_sort(rest.begin(), rest.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [rank, id] : rest) {
    out.push_back(id);
  }
  return out;
}

void ReturnTracker::submit(const VisualOdometry& vo, const VoResult& r,
                           const StereoCamera& calibration) {
  const Keyframe& kf = vo.keyframe();
  LocalizationJob job;
  job.twig = kf.id;
  job.landmarks = kf.landmarks;
  job.landmarks.descriptors = kf.landmarks.descriptors.clone();
  job.mono = kf.mono;
  job.mono.descriptors = kf.mono.descriptors.clone();
  job.calibration = calibration;
  if (chain_.initialised()) {
    job.kind = LocalizationJob::Kind::kTrack;
    job.trunk = chain_.trunk();
    // The chain's estimate of the keyframe: the leaf is at T_frame_keyframe from it.
    const Transform T_leaf_kf = r.new_keyframe ? Transform() : r.T_frame_keyframe;
    job.prior_T_twig_trunk = T_leaf_kf.inverse() * chain_.T_leaf_trunk();
  } else {
    job.kind = LocalizationJob::Kind::kPlace;
    job.candidates = placement_candidates(job.near);
    placing_ = true;
  }
  worker_.submit(std::move(job));
  submitted_frame_ = frames_;
}

std::optional<LocalizationResult> ReturnTracker::take_result() {
  const int latency = config_.result_latency_frames;
  if (config_.background && latency >= 0 && !worker_.idle()) {
    if (frames_ < submitted_frame_ + static_cast<uint64_t>(latency)) {
      return std::nullopt;  // not yet: it arrives exactly `latency` frames on
    }
    worker_.wait();
  }
  return worker_.take();
}

void ReturnTracker::apply(const LocalizationResult& result, const Transform& T_leaf_keyframe,
                          int64_t t_ns) {
  applied_.arrived = true;
  applied_.ok = result.ok;
  applied_.placement = result.kind == LocalizationJob::Kind::kPlace;
  applied_.ms = result.ms;
  if (applied_.placement) {
    placing_ = false;
  }
  // The keyframe the result is for, relative to the current one.
  const auto it = std::find_if(keyframes_.begin(), keyframes_.end(),
                               [&](const RecentKeyframe& k) { return k.id == result.twig; });
  if (it == keyframes_.end()) {
    applied_.ok = false;  // too old to carry over: the next keyframe tries again
    return;
  }
  applied_.frames_late = static_cast<int>(frames_ - it->frame);
  const Transform& T_current_twig = it->T_current_kf;
  if (!result.ok) {
    last_inliers_ = 0;
    if (chain_.initialised()) {
      chain_.localization_failed();
    }
    return;
  }
  applied_.inliers = result.inliers;
  last_inliers_ = result.inliers;
  // A late result is composed across VO's motion since its keyframe, and so is its
  // uncertainty: cov = cov_current_twig + Ad(T_current_twig) cov_twig_vertex Ad^T.
  const Transform T_current_vertex = T_current_twig * result.T_twig_vertex;
  const Matrix6d Ad = T_current_twig.adjoint();
  const Matrix6d cov_current_vertex = it->cov_current_kf + Ad * result.covariance * Ad.transpose();
  if (!chain_.initialised()) {
    chain_.initialise(result.vertex, T_current_vertex, cov_current_vertex, t_ns);
  } else {
    chain_.localized(result.vertex, T_current_vertex, cov_current_vertex);
  }
  chain_.update_leaf(T_leaf_keyframe, leaf_covariance_, t_ns);
}

void ReturnTracker::prefetch() {
  const uint64_t trunk = chain_.trunk();
  if (prefetched_trunk_ == trunk) {
    return;
  }
  // The direction of travel, with hysteresis: the trunk jitters by a vertex either way while
  // the leaf is between two of them, and a prefetch that followed each jitter would evict and
  // reload the window every time. It turns only when the trunk has gone back kTurnVertices
  // past the furthest point reached.
  if (!travel_extreme_) {
    travel_extreme_ = trunk;
  }
  if (towards_start_ ? trunk < *travel_extreme_ : trunk > *travel_extreme_) {
    travel_extreme_ = trunk;
  } else if (towards_start_ ? trunk >= *travel_extreme_ + kTurnVertices
                            : trunk + kTurnVertices <= *travel_extreme_) {
    towards_start_ = !towards_start_;
    travel_extreme_ = trunk;
  }
  prefetched_trunk_ = trunk;
  const LocalizerConfig& w = config_.localizer;
  // The window the next localization migrates, plus the vertices ahead of it in the direction
  // of travel and a margin behind.
  const int ahead = (towards_start_ ? w.window_before : w.window_after) + config_.prefetch_ahead;
  const int behind = (towards_start_ ? w.window_after : w.window_before) + config_.keep_behind;
  memory_.want(prefetch_order(graph_, trunk, towards_start_, ahead, behind));
  if (config_.background && config_.result_latency_frames >= 0) {
    memory_.wait_idle();  // deterministic: what is resident never depends on the loader's pace
  }
}

void ReturnTracker::on_frame(const VoResult& r, const VisualOdometry& vo,
                             const StereoCamera& calibration, int64_t t_ns) {
  applied_ = AppliedLocalization{};
  ++frames_;
  const Keyframe& kf = vo.keyframe();
  if (start_ && !chain_.initialised() && graph_.has_vertex(*start_)) {
    // This frame was tracked against the start vertex's keyframe, or became a keyframe with
    // VO's edge from it: the twig is the start vertex until new_twig below moves it on.
    chain_.initialise(*start_, Transform(), Matrix6d::Zero(), t_ns, false);
  }
  start_.reset();
  if (r.new_keyframe || keyframes_.empty()) {
    if (r.new_keyframe) {
      // T_new_kf = T_new_current T_current_kf: on left perturbations (Barfoot eq. 7.300),
      // cov_new = cov_edge + Ad(T_edge) cov_current Ad(T_edge)^T.
      const Transform& T_edge = vo.last_keyframe_edge();
      const Matrix6d Ad = T_edge.adjoint();
      for (RecentKeyframe& k : keyframes_) {
        k.T_current_kf = T_edge * k.T_current_kf;
        k.cov_current_kf =
            vo.last_keyframe_edge_covariance() + Ad * k.cov_current_kf * Ad.transpose();
      }
      if (chain_.initialised()) {
        chain_.new_twig(vo.last_keyframe_edge(), vo.last_keyframe_edge_covariance());
      }
    }
    keyframes_.push_back(RecentKeyframe{kf.id, Transform(), Matrix6d::Zero(), frames_});
    while (keyframes_.size() > kKeyframeMemory) {
      keyframes_.pop_front();
    }
    if (r.new_keyframe && pending_ && !placing_) {
      ++keyframes_skipped_;  // the worker was still on an earlier keyframe
    }
    pending_ = true;
  }
  const Transform T_leaf_kf = r.new_keyframe ? Transform() : r.T_frame_keyframe;
  leaf_covariance_ = r.new_keyframe ? Matrix6d::Zero() : r.covariance;
  if (chain_.initialised()) {
    chain_.update_leaf(T_leaf_kf, leaf_covariance_, t_ns);
  }
  // A result that arrived since the last frame first, so that the worker is free for this
  // frame's keyframe; then (inline) the result of the job submitted now.
  for (int pass = 0; pass < 2; ++pass) {
    if (const auto result = take_result()) {
      apply(*result, T_leaf_kf, t_ns);
      if (chain_.initialised()) {
        prefetch();  // around the new trunk, before the next job needs it
      }
    }
    // A keyframe is localized once the window around the trunk is resident: the loader is
    // given the frame it needs (after a placement or a jump of the trunk) rather than the
    // worker reading the disk itself.
    const bool window_ready =
        !chain_.initialised() ||
        memory_.all_resident(graph_.window(chain_.trunk(), config_.localizer.window_before,
                                           config_.localizer.window_after));
    if (pass == 0 && pending_ && worker_.idle() && window_ready) {
      submit(vo, r, calibration);
      pending_ = false;
    }
  }
  // Once per frame, where the trunk ends up: a dead-reckoned trunk that a localization moves
  // back within the same frame would otherwise evict and reload the window's far end.
  if (chain_.initialised()) {
    prefetch();
  }
}

}  // namespace homeward::perception
