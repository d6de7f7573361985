// Descriptor matching and stereo block matching on data with known answers: Hamming distances
// against OpenCV's own norm, planted matches among distractors, the guided search's radius, and
// block matching on images rendered with a known sub-pixel disparity.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/core.hpp>

#include "homeward/perception/descriptor_matching.hpp"
#include "homeward/perception/stereo_block_matching.hpp"

namespace homeward::perception {
namespace {

cv::Mat random_descriptors(int rows, std::mt19937& rng) {
  cv::Mat d(rows, 32, CV_8U);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 32; ++c) {
      d.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(rng));
    }
  }
  return d;
}

// A copy of row with `bits` of its 256 bits flipped: a noisy observation of the same feature.
void flip_bits(cv::Mat& d, int row, int bits, std::mt19937& rng) {
  std::uniform_int_distribution<int> bit(0, 255);
  for (int k = 0; k < bits; ++k) {
    const int b = bit(rng);
    d.at<uint8_t>(row, b / 8) ^= static_cast<uint8_t>(1u << (b % 8));
  }
}

TEST(DescriptorMatching, HammingDistanceAgreesWithOpenCv) {
  std::mt19937 rng(1);
  const cv::Mat a = random_descriptors(50, rng), b = random_descriptors(50, rng);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(hamming_distance(a.ptr<uint8_t>(i), b.ptr<uint8_t>(i), 32),
              static_cast<int>(cv::norm(a.row(i), b.row(i), cv::NORM_HAMMING)));
  }
  const uint8_t zeros[32] = {},
                ones[32] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                            0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                            0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
  EXPECT_EQ(hamming_distance(zeros, ones, 32), 256);
  EXPECT_EQ(hamming_distance(ones, ones, 32), 0);
}

TEST(DescriptorMatching, FindsPlantedMatchesAndNothingForUnrelatedFeatures) {
  std::mt19937 rng(2);
  const cv::Mat reference = random_descriptors(300, rng);
  // The first 200 current rows observe reference rows 7k mod 300 with 20 bits of noise; the
  // other 100 are unrelated features (random descriptors sit ~128 bits from everything).
  cv::Mat current = random_descriptors(300, rng);
  for (int i = 0; i < 200; ++i) {
    reference.row((7 * i) % 300).copyTo(current.row(i));
    flip_bits(current, i, 20, rng);
  }
  const auto pairs =
      match_descriptors(reference, current, MatchCriteria{cv::NORM_HAMMING, 0.8, 64});
  int right = 0, wrong = 0;
  for (const auto& [r, c] : pairs) {
    (c < 200 && r == (7 * c) % 300 ? right : wrong)++;
  }
  EXPECT_GE(right, 195);
  EXPECT_EQ(wrong, 0);
}

TEST(DescriptorMatching, GuidedSearchLooksOnlyNearThePrediction) {
  std::mt19937 rng(3);
  const cv::Mat reference = random_descriptors(2, rng);
  // Current feature 0 is reference 0 seen 10 px from where it was predicted; current feature 1
  // is reference 1 seen 200 px away from its prediction (a wrong prior): not a candidate.
  cv::Mat current = reference.clone();
  flip_bits(current, 0, 10, rng);
  const std::vector<Eigen::Vector2f> predicted = {{100.0f, 100.0f}, {300.0f, 200.0f}};
  const std::vector<Eigen::Vector2f> seen = {{108.0f, 106.0f}, {500.0f, 200.0f}};
  const GuidedSearch search{&predicted, &seen, 40.0f, 640, 480};
  const auto pairs =
      match_descriptors_near(reference, current, MatchCriteria{cv::NORM_HAMMING, 0.8, 64}, search);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(0, 0));
  // Without the guide both are found.
  EXPECT_EQ(match_descriptors(reference, current, MatchCriteria{cv::NORM_HAMMING, 0.8, 64}).size(),
            2u);
}

// A smooth random texture, sampled at any real column: the right image is the left one seen
// d pixels to the left, exactly, with a brightness offset between the cameras.
struct Texture {
  std::vector<double> a, fx, fy, px, py;
  explicit Texture(int waves) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> amp(4.0, 14.0), freq(0.05, 0.9), phase(0.0, 6.28);
    for (int k = 0; k < waves; ++k) {
      a.push_back(amp(rng));
      fx.push_back(freq(rng));
      fy.push_back(freq(rng));
      px.push_back(phase(rng));
      py.push_back(phase(rng));
    }
  }
  double operator()(double x, double y) const {
    double v = 128.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      v += a[k] * std::sin(fx[k] * x + px[k]) * std::cos(fy[k] * y + py[k]);
    }
    return v;
  }
};

cv::Mat render(const Texture& t, double shift, double offset, int w, int h) {
  cv::Mat img(h, w, CV_8U);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(t(x + shift, y) + offset);
    }
  }
  return img;
}

TEST(StereoBlockMatcher, MeasuresAKnownSubPixelDisparityDespiteAGainOffset) {
  const Texture texture(24);
  const int w = 320, h = 120;
  const double disparity = 23.4;
  const cv::Mat left = render(texture, 0.0, 0.0, w, h);
  const cv::Mat right = render(texture, disparity, 12.0, w, h);  // u_right = u_left - d
  Features f;
  f.descriptors = cv::Mat(0, 32, CV_8U);
  for (int x = 60; x < 300; x += 20) {
    for (int y = 20; y < 100; y += 20) {
      f.keypoints.emplace_back(cv::Point2f(static_cast<float>(x), static_cast<float>(y)), 7.0f);
    }
  }
  StereoBlockMatcher matcher{StereoConfig{}};
  const auto columns = matcher.columns(f, left, right);
  int measured = 0;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (std::isfinite(columns[i])) {
      ++measured;
      EXPECT_NEAR(f.keypoints[i].pt.x - columns[i], disparity, 0.25) << i;
    }
  }
  EXPECT_GE(measured, static_cast<int>(columns.size() * 9 / 10));
}

TEST(StereoBlockMatcher, FindsNothingOnAFeaturelessWall) {
  const cv::Mat flat(120, 320, CV_8U, cv::Scalar(90));
  Features f;
  f.descriptors = cv::Mat(0, 32, CV_8U);
  f.keypoints.emplace_back(cv::Point2f(200.0f, 60.0f), 7.0f);
  StereoBlockMatcher matcher{StereoConfig{}};
  EXPECT_FALSE(std::isfinite(matcher.columns(f, flat, flat)[0]))
      << "every disparity costs the same: no unique match";
}

}  // namespace
}  // namespace homeward::perception
