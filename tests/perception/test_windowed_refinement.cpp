// The windowed bundle adjustment on a synthetic window with known truth: noisy VO edges go in,
// refined edges must come out closer to the truth; a step without shared landmarks keeps its
// VO estimate through the prior instead of floating.

#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/windowed_refinement.hpp"

namespace homeward::perception {
namespace {

const StereoCamera kCal{350.0, 350.0, 335.5, 187.5, 0.12, 672, 376};

struct Scene {
  std::vector<Transform> T_k_world;  // truth
  std::vector<WindowKeyframe> window;
};

Scene make_scene(int keyframes, std::mt19937& rng, bool break_at_3 = false) {
  std::uniform_real_distribution<double> xy(-4.0, 4.0), depth(4.0, 12.0);
  std::normal_distribution<double> px(0.0, 0.5), edge_noise(0.0, 0.03);
  Scene s;
  for (int k = 0; k < keyframes; ++k) {
    // The camera moves 0.5 m along its z (forward) per keyframe, turning slightly.
    s.T_k_world.push_back(
        Transform::exp((Vector6d() << 0, 0, -0.5 * k, 0, 0.01 * k, 0).finished()));
  }
  std::vector<Eigen::Vector3d> world;
  for (int i = 0; i < 300; ++i) {
    world.emplace_back(xy(rng), xy(rng), depth(rng) + 0.5 * keyframes);
  }
  std::vector<std::vector<int>> index(static_cast<std::size_t>(keyframes));
  for (int k = 0; k < keyframes; ++k) {
    auto lm = std::make_shared<StereoLandmarks>();
    index[static_cast<std::size_t>(k)].assign(world.size(), -1);
    for (std::size_t i = 0; i < world.size(); ++i) {
      const Eigen::Vector3d p = s.T_k_world[static_cast<std::size_t>(k)] * world[i];
      const double u = kCal.fx * p.x() / p.z() + kCal.cx + px(rng);
      const double v = kCal.fy * p.y() / p.z() + kCal.cy + px(rng);
      const double ur = kCal.fx * (p.x() - kCal.baseline_m) / p.z() + kCal.cx + px(rng);
      Eigen::Vector3d q;
      Eigen::Matrix3d cov;
      if (p.z() < 1.0 || !triangulate(kCal, u, v, ur, 0.5, q, cov)) {
        continue;
      }
      index[static_cast<std::size_t>(k)][i] = static_cast<int>(lm->size());
      lm->points.push_back(q);
      lm->covariances.push_back(cov);
      lm->left_px.emplace_back(u, v);
      lm->right_u.push_back(ur);
      lm->octave.push_back(0);
    }
    lm->descriptors = cv::Mat(static_cast<int>(lm->size()), 32, CV_8U, cv::Scalar(0));
    WindowKeyframe kf;
    kf.id = static_cast<uint64_t>(100 + k);
    kf.landmarks = lm;
    if (k > 0) {
      const Transform truth = s.T_k_world[static_cast<std::size_t>(k)] *
                              s.T_k_world[static_cast<std::size_t>(k) - 1].inverse();
      kf.T_this_previous =
          Transform::exp((Vector6d() << edge_noise(rng), edge_noise(rng), edge_noise(rng),
                          0.3 * edge_noise(rng), 0.3 * edge_noise(rng), 0.3 * edge_noise(rng))
                             .finished()) *
          truth;
      kf.covariance = Matrix6d::Identity() * 0.03 * 0.03;
      if (!(break_at_3 && k == 3)) {
        for (std::size_t i = 0; i < world.size(); ++i) {
          const int a = index[static_cast<std::size_t>(k) - 1][i];
          const int b = index[static_cast<std::size_t>(k)][i];
          if (a >= 0 && b >= 0) {
            kf.matches_to_previous.emplace_back(a, b);
          }
        }
      }
    }
    s.window.push_back(std::move(kf));
  }
  return s;
}

double edge_error(const Transform& estimate, const Transform& truth) {
  return (estimate * truth.inverse()).r().norm();
}

TEST(WindowedRefinement, BringsNoisyVoEdgesCloserToTheTruth) {
  std::mt19937 rng(5);
  const Scene s = make_scene(8, rng);
  const auto r = refine_window(s.window, kCal, WindowConfig{});
  ASSERT_EQ(r.edges.size(), 7u);
  EXPECT_GT(r.tracks, 100);
  EXPECT_LT(r.final_cost, r.initial_cost);
  double before = 0.0, after = 0.0;
  for (std::size_t k = 1; k < 8; ++k) {
    const Transform truth = s.T_k_world[k] * s.T_k_world[k - 1].inverse();
    before += edge_error(s.window[k].T_this_previous, truth);
    after += edge_error(r.edges[k - 1].T_to_from, truth);
    EXPECT_EQ(r.edges[k - 1].from, s.window[k - 1].id);
    EXPECT_EQ(r.edges[k - 1].to, s.window[k].id);
  }
  EXPECT_LT(after, 0.3 * before) << "before " << before << " m, after " << after << " m";
}

TEST(WindowedRefinement, AStepWithoutSharedLandmarksKeepsItsVoEstimate) {
  std::mt19937 rng(6);
  const Scene s = make_scene(6, rng, true);
  const auto r = refine_window(s.window, kCal, WindowConfig{});
  ASSERT_EQ(r.edges.size(), 5u);
  // Edge 2 -> 3 has no tracks: the prior holds it at the VO estimate (not at some float).
  EXPECT_LT(edge_error(r.edges[2].T_to_from, s.window[3].T_this_previous), 0.02);
}

TEST(WindowedRefiner, RunsInItsOwnThreadAndDeliversResults) {
  std::mt19937 rng(7);
  const Scene s = make_scene(5, rng);
  WindowedRefiner refiner(WindowConfig{}, kCal);
  for (const auto& kf : s.window) {
    refiner.add_keyframe(kf);
  }
  refiner.drain();
  int results = 0;
  while (auto r = refiner.take_result()) {
    ++results;
    EXPECT_FALSE(r->edges.empty());
  }
  EXPECT_GE(results, 1);
}

}  // namespace
}  // namespace homeward::perception
