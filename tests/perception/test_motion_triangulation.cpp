// Far landmarks from motion: a point 60 m away has 0.7 px of disparity with a 0.12 m baseline
// (too little for stereo), but two keyframes 3 m apart triangulate it.

#include <gtest/gtest.h>

#include <random>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/motion_triangulation.hpp"

namespace homeward::perception {
namespace {

const StereoCamera kCal{350.0, 350.0, 335.5, 187.5, 0.12, 672, 376};

Eigen::Vector2d project(const Eigen::Vector3d& p) {
  return Eigen::Vector2d(kCal.fx * p.x() / p.z() + kCal.cx, kCal.fy * p.y() / p.z() + kCal.cy);
}

TEST(MotionTriangulation, RecoversAFarPointAcrossTheKeyframeBaseline) {
  // The camera moves 3 m sideways (its x) between the keyframes.
  const Transform T_new_prev(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-3.0, 0.0, 0.0));
  const Eigen::Vector3d p_prev(4.0, -2.0, 60.0);
  const Eigen::Vector3d p_new = T_new_prev * p_prev;
  EXPECT_LT(kCal.fx * kCal.baseline_m / p_prev.z(), 1.0) << "stereo cannot range it";
  Eigen::Vector3d p;
  ASSERT_TRUE(triangulate_two_views(kCal, T_new_prev, project(p_prev), project(p_new),
                                    MotionTriangulationConfig{}, p));
  EXPECT_LT((p - p_new).norm(), 1e-6);
}

TEST(MotionTriangulation, MatchesFeaturesAndGivesDepthUncertaintyItsSize) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> xy(-15.0, 15.0), depth(40.0, 90.0);
  std::normal_distribution<double> px(0.0, 0.3);
  const Transform T_new_prev(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-3.0, 0.0, -1.0));
  MonoFeatures prev, cur;
  prev.descriptors = cv::Mat(100, 32, CV_8U);
  cv::randu(prev.descriptors, 0, 255);
  cur.descriptors = prev.descriptors.clone();
  std::vector<Eigen::Vector3d> truth;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(xy(rng), xy(rng), depth(rng));
    truth.push_back(T_new_prev * p);
    prev.px.push_back(project(p) + Eigen::Vector2d(px(rng), px(rng)));
    cur.px.push_back(project(T_new_prev * p) + Eigen::Vector2d(px(rng), px(rng)));
    prev.octave.push_back(0);
    cur.octave.push_back(0);
  }
  const auto lm = triangulate_from_motion(prev, cur, T_new_prev, kCal, MotionTriangulationConfig{},
                                          cv::NORM_HAMMING);
  ASSERT_GT(lm.size(), 80u);
  int within = 0;
  for (std::size_t i = 0; i < lm.size(); ++i) {
    EXPECT_FALSE(lm.stereo(i));
    EXPECT_TRUE(std::isnan(lm.right_u[i]));
    // Find its truth by the pixel it was seen at.
    std::size_t j = 0;
    while ((cur.px[j] - lm.left_px[i]).norm() > 1e-9) {
      ++j;
    }
    const double e = (lm.points[i] - truth[j]).z();
    const double sigma = std::sqrt(lm.covariances[i](2, 2));
    EXPECT_GT(sigma, std::sqrt(lm.covariances[i](0, 0))) << "depth is the uncertain direction";
    within += std::abs(e) <= 3.0 * sigma;
  }
  EXPECT_GE(within, static_cast<int>(0.95 * static_cast<double>(lm.size())));
}

TEST(MotionTriangulation, RejectsTooLittleParallax) {
  const Transform T_new_prev(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -0.05));
  const Eigen::Vector3d p_prev(1.0, 1.0, 80.0);
  Eigen::Vector3d p;
  EXPECT_FALSE(triangulate_two_views(kCal, T_new_prev, project(p_prev),
                                     project(T_new_prev * p_prev), MotionTriangulationConfig{}, p));
}

}  // namespace
}  // namespace homeward::perception
