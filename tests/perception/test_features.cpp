// The feature extractor's descriptors are ORB's: rBRIEF computed level by level on the pyramid
// FAST ran on must give, bit for bit, what cv::ORB::compute gives over the whole image for the
// same keypoints (its own pyramid), so that the shortcut changes the cost and nothing else.

#include <gtest/gtest.h>

#include <memory>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "homeward/perception/features.hpp"
#include "rendered_sequence.hpp"

namespace homeward::perception {
namespace {

TEST(OrbFeatures, DescriptorsAreOpenCvOrbsForTheSameKeypoints) {
  test::RenderedSequence sequence(2, 0.6, 0.0);
  auto frame = std::make_unique<ipc::StereoFrame>();
  sequence.render(0, *frame);
  const cv::Mat gray(frame->height, frame->width, CV_8UC1, frame->left);
  const FeatureConfig config;
  const Features f = make_feature_extractor(config)->extract(gray);
  ASSERT_GT(f.keypoints.size(), 300u) << "too few features to say anything";
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
  int levels_seen = 0;
  for (int l = 0; l < config.levels; ++l) {
    levels_seen += std::any_of(f.keypoints.begin(), f.keypoints.end(),
                               [l](const cv::KeyPoint& k) { return k.octave == l; });
  }
  EXPECT_EQ(levels_seen, config.levels) << "every pyramid level must be exercised";

  // OpenCV's ORB with the extractor's pyramid and border, describing the same keypoints; it may
  // reorder them, so each carries its index.
  const auto orb =
      cv::ORB::create(3 * config.max_features, static_cast<float>(config.scale_factor),
                      config.levels, 19, 0, 2, cv::ORB::FAST_SCORE, 31, config.fast_threshold);
  std::vector<cv::KeyPoint> keypoints = f.keypoints;
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    keypoints[static_cast<std::size_t>(i)].class_id = i;
  }
  cv::Mat reference;
  orb->compute(gray, keypoints, reference);
  ASSERT_EQ(keypoints.size(), f.keypoints.size()) << "ORB dropped keypoints the extractor kept";
  int differing = 0;
  for (int j = 0; j < reference.rows; ++j) {
    const int i = keypoints[static_cast<std::size_t>(j)].class_id;
    differing += cv::norm(reference.row(j), f.descriptors.row(i), cv::NORM_HAMMING) > 0 ? 1 : 0;
  }
  EXPECT_EQ(differing, 0) << "of " << reference.rows << " descriptors";
}

}  // namespace
}  // namespace homeward::perception
