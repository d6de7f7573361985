#include "homeward/perception/visual_odometry.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <opencv2/features2d.hpp>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/stereo_camera_msg.hpp"

namespace homeward::perception {

void VoConfig::read(const ConfigNode& n) {
  features.read(n.section("features"));
  stereo.read(n.section("stereo"));
  mlesac.read(n.section("mlesac"));
  refine.read(n.section("refine"));
  const ConfigNode m = n.section("motion");
  m.read("min_parallax_rad", motion.min_parallax_rad);
  m.read("max_reprojection_px", motion.max_reprojection_px);
  m.read("max_depth_m", motion.max_depth_m);
  m.read("ratio", motion.ratio);
  m.read("max_descriptor_distance", motion.max_descriptor_distance);
  m.read("pixel_sigma_px", motion.pixel_sigma_px);
  n.read("triangulate_from_motion", triangulate_from_motion);
  n.read("match_ratio", match_ratio);
  n.read("max_match_distance", max_match_distance);
  n.read("match_radius_px", match_radius_px);
  n.read("min_inliers", min_inliers);
  n.read("keyframe_min_inliers", keyframe_min_inliers);
  n.read("keyframe_translation_m", keyframe_translation_m);
  n.read("keyframe_rotation_rad", keyframe_rotation_rad);
}

void VoConfig::validate(const ConfigNode& n) const {
  features.validate(n.section("features"));
  stereo.validate(n.section("stereo"));
  mlesac.validate(n.section("mlesac"));
  refine.validate(n.section("refine"));
  n.require(match_ratio > 0.0 && match_ratio <= 1.0, "match_ratio", "must be in (0, 1]");
  n.require(min_inliers >= 3, "min_inliers", "must be at least 3");
  n.require(match_radius_px >= 0.0, "match_radius_px", "must be >= 0 (0: every pair compared)");
  n.require(keyframe_min_inliers >= min_inliers, "keyframe_min_inliers",
            "must be at least min_inliers");
  n.require(keyframe_translation_m > 0.0, "keyframe_translation_m", "must be > 0");
  n.require(keyframe_rotation_rad > 0.0, "keyframe_rotation_rad", "must be > 0");
  const ConfigNode m = n.section("motion");
  m.require(motion.min_parallax_rad > 0.0, "min_parallax_rad", "must be > 0");
  m.require(motion.max_reprojection_px > 0.0, "max_reprojection_px", "must be > 0");
  m.require(motion.ratio > 0.0 && motion.ratio <= 1.0, "ratio", "must be in (0, 1]");
  m.require(motion.max_descriptor_distance > 0, "max_descriptor_distance", "must be > 0");
  m.require(motion.pixel_sigma_px > 0.0, "pixel_sigma_px", "must be > 0");
  m.require(motion.max_depth_m > 0.0, "max_depth_m", "must be > 0");
}

namespace {
double ms_since(int64_t t0) { return static_cast<double>(monotonic_now_ns() - t0) / 1e6; }

void append(StereoLandmarks& to, const StereoLandmarks& more) {
  if (more.size() == 0) {
    return;
  }
  if (to.from_motion.size() != to.size()) {
    to.from_motion.assign(to.size(), 0);
  }
  to.points.insert(to.points.end(), more.points.begin(), more.points.end());
  to.covariances.insert(to.covariances.end(), more.covariances.begin(), more.covariances.end());
  to.left_px.insert(to.left_px.end(), more.left_px.begin(), more.left_px.end());
  to.right_u.insert(to.right_u.end(), more.right_u.begin(), more.right_u.end());
  to.octave.insert(to.octave.end(), more.octave.begin(), more.octave.end());
  to.from_motion.insert(to.from_motion.end(), more.from_motion.begin(), more.from_motion.end());
  cv::Mat joined;
  cv::vconcat(to.descriptors, more.descriptors, joined);
  to.descriptors = joined;
}
}  // namespace

namespace {

// Where the reference landmarks fall in the current left image under the motion prior.
std::vector<Eigen::Vector2f> predicted_px(const StereoLandmarks& ref, const Transform& T_cur_ref,
                                          const StereoCamera& c) {
  std::vector<Eigen::Vector2f> out(ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Eigen::Vector3d p = T_cur_ref * ref.points[i];
    out[i] = p.z() > 0.1 ? Eigen::Vector2f(static_cast<float>(c.fx * p.x() / p.z() + c.cx),
                                           static_cast<float>(c.fy * p.y() / p.z() + c.cy))
                         : Eigen::Vector2f::Constant(std::numeric_limits<float>::quiet_NaN());
  }
  return out;
}

std::vector<Eigen::Vector2f> as_float(const std::vector<Eigen::Vector2d>& px) {
  std::vector<Eigen::Vector2f> out;
  out.reserve(px.size());
  for (const auto& p : px) {
    out.push_back(p.cast<float>());
  }
  return out;
}

}  // namespace

std::pair<MatchPairs, MatchPairs> VisualOdometry::match_to_reference(
    const StereoLandmarks& ref, const StereoLandmarks& cur, const MonoFeatures& cur_mono,
    const StereoCamera& calibration, const Transform& prior) const {
  const MatchCriteria criteria{front_end_->norm_type(), config_.match_ratio,
                               static_cast<double>(config_.max_match_distance)};
  const std::vector<Eigen::Vector2f> ref_px = predicted_px(ref, prior, calibration);
  const std::vector<Eigen::Vector2f> cur_px = as_float(cur.left_px);
  const std::vector<Eigen::Vector2f> mono_px = as_float(cur_mono.px);
  // The image's extent, as far as the features show it (the grid's size only).
  Eigen::Vector2f extent(1.0f, 1.0f);
  for (const auto* px : {&cur_px, &mono_px}) {
    for (const auto& p : *px) {
      extent = extent.cwiseMax(p + Eigen::Vector2f::Ones());
    }
  }
  auto match = [&](const cv::Mat& current, const std::vector<Eigen::Vector2f>& px, bool guided) {
    const GuidedSearch search{&ref_px, &px, static_cast<float>(config_.match_radius_px),
                              static_cast<int>(extent.x()), static_cast<int>(extent.y())};
    return front_end_->match(ref.descriptors, current, criteria, guided ? &search : nullptr);
  };
  // Guided by the prior's projection where it predicts well; where it finds too few (a prior
  // gone wrong after a failure, a sudden turn), every pair is compared instead.
  const bool can_guide = config_.match_radius_px > 0.0 && criteria.norm_type == cv::NORM_HAMMING;
  bool guided = can_guide;
  MatchPairs pairs = match(cur.descriptors, cur_px, guided);
  if (guided && static_cast<int>(pairs.size()) < config_.keyframe_min_inliers) {
    MatchPairs all = match(cur.descriptors, cur_px, false);
    if (all.size() > pairs.size()) {
      pairs = std::move(all);
      guided = false;
    }
  }
  // Reference landmarks not matched in 3D may still be seen in the left image only.
  MatchPairs mono_pairs;
  if (!cur_mono.descriptors.empty()) {
    std::vector<uint8_t> taken(ref.size(), 0);
    for (const auto& pr : pairs) {
      taken[static_cast<std::size_t>(pr.first)] = 1;
    }
    for (const auto& pr : match(cur_mono.descriptors, mono_px, guided)) {
      if (taken[static_cast<std::size_t>(pr.first)] == 0) {
        mono_pairs.push_back(pr);
      }
    }
  }
  return {std::move(pairs), std::move(mono_pairs)};
}

VisualOdometry::VisualOdometry(const VoConfig& config)
    : config_(config), front_end_(make_cpu_front_end(config.features, config.stereo)) {}

StereoLandmarks VisualOdometry::landmarks_of(const ipc::StereoFrame& frame, VoTiming& timing,
                                             MonoFeatures* mono) {
  const cv::Mat left(frame.height, frame.width, CV_8UC1, const_cast<uint8_t*>(frame.left));
  const cv::Mat right(frame.height, frame.width, CV_8UC1, const_cast<uint8_t*>(frame.right));
  FrontEndTiming t;
  StereoLandmarks lm = front_end_->landmarks(left, right, ipc::stereo_camera(frame), mono, t);
  timing.extraction_left_ms = t.extraction_left_ms;
  timing.extraction_right_ms = t.extraction_right_ms;
  timing.stereo_ms = t.stereo_ms;
  return lm;
}

VoResult VisualOdometry::estimate(const StereoLandmarks& ref, const StereoLandmarks& cur,
                                  const MonoFeatures& cur_mono, const StereoCamera& calibration,
                                  const Transform& prior) {
  VoResult r;
  r.landmarks = static_cast<int>(cur.size());
  int64_t t0 = monotonic_now_ns();
  const auto [pairs, mono_pairs] = match_to_reference(ref, cur, cur_mono, calibration, prior);
  r.timing.matching_ms = ms_since(t0);
  r.matches = static_cast<int>(pairs.size() + mono_pairs.size());
  r.T_frame_keyframe = prior;
  t0 = monotonic_now_ns();
  if (static_cast<int>(pairs.size()) < config_.min_inliers) {
    return r;
  }
  // MLESAC on 3D-3D correspondences: p_cur = T_cur_ref p_ref.
  std::vector<Correspondence> corr;
  corr.reserve(pairs.size());
  for (const auto& [i_ref, i_cur] : pairs) {
    corr.push_back(Correspondence{cur.points[static_cast<std::size_t>(i_cur)],
                                  ref.points[static_cast<std::size_t>(i_ref)],
                                  cur.covariances[static_cast<std::size_t>(i_cur)] +
                                      ref.covariances[static_cast<std::size_t>(i_ref)]});
  }
  const MlesacResult m = mlesac(corr, config_.mlesac, rng_);
  r.timing.mlesac_ms = ms_since(t0);
  t0 = monotonic_now_ns();
  // Refine with the reference landmarks fixed: first over every match under the robust loss,
  // then again over the reprojection inliers alone. Two seeds: MLESAC's hypothesis, and the
  // motion prior (the last motion carried on), because a 3D-3D fit is dominated by the depth
  // noise of far points and can miss where reprojection does not. The seed that ends with more
  // inliers wins.
  std::vector<StereoObservation> obs;
  obs.reserve(pairs.size() + mono_pairs.size());
  for (const auto& [i_ref, i_cur] : pairs) {
    const auto ic = static_cast<std::size_t>(i_cur);
    obs.push_back(StereoObservation{ref.points[static_cast<std::size_t>(i_ref)],
                                    cur.left_px[ic].x(), cur.left_px[ic].y(), cur.right_u[ic],
                                    config_.stereo.pixel_sigma_px * std::pow(1.2, cur.octave[ic]),
                                    cur.stereo(ic)});
  }
  for (const auto& [i_ref, i_cur] : mono_pairs) {
    const auto ic = static_cast<std::size_t>(i_cur);
    obs.push_back(StereoObservation{
        ref.points[static_cast<std::size_t>(i_ref)], cur_mono.px[ic].x(), cur_mono.px[ic].y(), 0.0,
        config_.stereo.pixel_sigma_px * std::pow(1.2, cur_mono.octave[ic]), false});
  }
  auto two_pass = [&](const Transform& seed) {
    RefineResult first = refine_pose(seed, obs, calibration, config_.refine, false);
    if (!first.ok) {
      return first;
    }
    std::vector<StereoObservation> inliers;
    for (const auto& o : obs) {
      if (reprojection_error(first.T_cur_ref, o, calibration) <= config_.refine.inlier_threshold) {
        inliers.push_back(o);
      }
    }
    if (static_cast<int>(inliers.size()) < config_.min_inliers) {
      return first;
    }
    return refine_pose(first.T_cur_ref, inliers, calibration, config_.refine, false);
  };
  RefineResult refined = two_pass(prior);
  if (m.ok && m.inliers.size() >= 3) {
    const RefineResult from_mlesac = two_pass(m.T_a_b);
    if (from_mlesac.ok && (!refined.ok || from_mlesac.inliers > refined.inliers)) {
      refined = from_mlesac;
    }
  }
  if (refined.ok && refined.inliers >= config_.min_inliers) {
    // The covariance of the winner, on its inliers.
    std::vector<StereoObservation> inliers;
    for (const auto& o : obs) {
      if (reprojection_error(refined.T_cur_ref, o, calibration) <=
          config_.refine.inlier_threshold) {
        inliers.push_back(o);
      }
    }
    const RefineResult with_cov =
        refine_pose(refined.T_cur_ref, inliers, calibration, config_.refine, true);
    if (with_cov.ok) {
      refined = with_cov;
    }
  }
  r.timing.refinement_ms = ms_since(t0);
  if (!refined.ok || refined.inliers < config_.min_inliers) {
    return r;
  }
  r.ok = true;
  r.T_frame_keyframe = refined.T_cur_ref;
  r.covariance = refined.covariance;
  r.inliers = refined.inliers;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (reprojection_error(refined.T_cur_ref, obs[k], calibration) >
        config_.refine.inlier_threshold) {
      continue;
    }
    if (k < pairs.size()) {
      r.inlier_pairs.push_back(pairs[k]);
    } else {
      ++r.mono_inliers;
    }
  }
  return r;
}

Transform VisualOdometry::prior_at(int64_t t_ns) const {
  const double dt_s = last_frame_t_ns_ >= 0 ? ns_to_seconds(t_ns - last_frame_t_ns_) : 0.0;
  // A clock that went back (a replay restarted) moves nothing.
  return Transform::exp(velocity_ * std::max(0.0, dt_s)) * last_T_frame_keyframe_;
}

VoResult VisualOdometry::process(const ipc::StereoFrame& frame) {
  VoTiming timing;
  MonoFeatures mono;
  StereoLandmarks current = landmarks_of(frame, timing, &mono);
  if (!keyframe_) {
    keyframe_ = std::make_unique<Keyframe>(
        Keyframe{next_id_++, frame.t_ns, std::move(current), {}, std::move(mono)});
    last_frame_t_ns_ = frame.t_ns;
    VoResult r;
    r.ok = true;
    r.new_keyframe = true;
    r.landmarks = static_cast<int>(keyframe_->landmarks.size());
    r.timing = timing;
    edge_T_new_prev_ = Transform();
    edge_cov_ = Matrix6d::Identity() * 1e-12;
    return r;
  }
  const Transform prior = prior_at(frame.t_ns);
  const double dt_s = last_frame_t_ns_ >= 0 ? ns_to_seconds(frame.t_ns - last_frame_t_ns_) : 0.0;
  last_frame_t_ns_ = frame.t_ns;
  if (static_cast<int>(current.size()) < config_.min_inliers) {
    // A blind frame (black, blown out, lens covered): dead-reckon on the prior, and keep the
    // keyframe, so that tracking resumes against it when the view comes back instead of
    // against a keyframe with nothing in it.
    VoResult r;
    r.ok = false;
    r.T_frame_keyframe = prior;
    r.covariance = Matrix6d::Identity();
    r.covariance.topLeftCorner<3, 3>() *= 0.25;
    r.covariance.bottomRightCorner<3, 3>() *= 0.01;
    r.landmarks = static_cast<int>(current.size());
    r.timing = timing;
    last_T_frame_keyframe_ = prior;
    return r;
  }
  const StereoCamera camera = ipc::stereo_camera(frame);
  VoResult r = estimate(keyframe_->landmarks, current, mono, camera, prior);
  r.timing.extraction_left_ms = timing.extraction_left_ms;
  r.timing.extraction_right_ms = timing.extraction_right_ms;
  r.timing.stereo_ms = timing.stereo_ms;
  if (!r.ok) {
    // Dead-reckon on the constant-velocity prior, with a covariance that says so.
    r.T_frame_keyframe = prior;
    r.covariance = Matrix6d::Identity();
    r.covariance.topLeftCorner<3, 3>() *= 0.25;      // (0.5 m)^2
    r.covariance.bottomRightCorner<3, 3>() *= 0.01;  // (0.1 rad)^2
  }
  if (dt_s > 0.0) {
    velocity_ = (r.T_frame_keyframe * last_T_frame_keyframe_.inverse()).log() / dt_s;
  }
  const bool far = r.T_frame_keyframe.translation_norm() > config_.keyframe_translation_m ||
                   r.T_frame_keyframe.rotation_angle() > config_.keyframe_rotation_rad;
  if (!r.ok || r.inliers < config_.keyframe_min_inliers || far) {
    const int64_t t0 = monotonic_now_ns();
    r.new_keyframe = true;
    edge_T_new_prev_ = r.T_frame_keyframe;
    edge_cov_ = r.covariance;
    if (r.ok && config_.triangulate_from_motion) {
      // Far landmarks: the features neither keyframe could place in stereo, across the
      // baseline VO just measured. Appended after the stereo landmarks, whose indices the
      // refinement's tracks use.
      const StereoLandmarks distant =
          triangulate_from_motion(keyframe_->mono, mono, r.T_frame_keyframe, camera, config_.motion,
                                  front_end_->norm_type());
      r.motion_landmarks = static_cast<int>(distant.size());
      append(current, distant);
    }
    keyframe_ = std::make_unique<Keyframe>(
        Keyframe{next_id_++, frame.t_ns, std::move(current), r.inlier_pairs, std::move(mono)});
    last_T_frame_keyframe_ = Transform();
    r.timing.keyframe_ms = ms_since(t0);
  } else {
    last_T_frame_keyframe_ = r.T_frame_keyframe;
  }
  return r;
}

}  // namespace homeward::perception
