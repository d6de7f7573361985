#include "homeward/perception/stereo_block_matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace homeward::perception {
namespace {

// Sum of a (2h+1)^2 window centred on (u, v) from an integral image.
int window_sum(const cv::Mat& integral, int u, int v, int h) {
  const int x0 = u - h, y0 = v - h, x1 = u + h + 1, y1 = v + h + 1;
  return integral.at<int>(y1, x1) - integral.at<int>(y0, x1) - integral.at<int>(y1, x0) +
         integral.at<int>(y0, x0);
}

}  // namespace

// 16-bit costs: each pixel's difference, means removed, is below 2 * 255, so a window of up to
// 9x9 pixels sums below 2^16 (block_half_size <= 4), and 16-bit lanes double the vector width
// of the inner loop over 32-bit ones.
struct StereoBlockMatcher::Costs {
  std::vector<uint16_t> cost;  // per disparity step, index k: column u_first + k
  std::vector<int16_t> offset;
  int u_first = 0;
};

namespace {
using Costs = StereoBlockMatcher::Costs;

// SAD of the zero-mean windows for every right column in [u_first, u_last].
void window_costs(const cv::Mat& left, const cv::Mat& right, const cv::Mat& right_integral, int ul,
                  int vr, int h, int u_first, int u_last, int left_mean_sum, Costs& c) {
  const int n = u_last - u_first + 1;
  const int area = (2 * h + 1) * (2 * h + 1);
  c.u_first = u_first;
  c.cost.assign(static_cast<std::size_t>(n), 0);
  c.offset.resize(static_cast<std::size_t>(n));
  const float inv_area = 1.0f / static_cast<float>(area);
  for (int k = 0; k < n; ++k) {
    // The mean difference of the two windows, rounded to a grey level.
    const int diff = left_mean_sum - window_sum(right_integral, u_first + k, vr, h);
    const float mean = static_cast<float>(diff) * inv_area;
    c.offset[static_cast<std::size_t>(k)] =
        static_cast<int16_t>(mean + (mean >= 0.0f ? 0.5f : -0.5f));  // rounded, no libm call
  }
  uint16_t* cost = c.cost.data();
  const int16_t* off = c.offset.data();
  for (int dy = -h; dy <= h; ++dy) {
    const uint8_t* a = left.ptr<uint8_t>(vr + dy) + ul - h;
    const uint8_t* b = right.ptr<uint8_t>(vr + dy) + u_first - h;
    for (int dx = 0; dx <= 2 * h; ++dx) {
      const int16_t av = a[dx];
      const uint8_t* bd = b + dx;
      for (int k = 0; k < n; ++k) {  // contiguous in k: the compiler vectorises it
        const auto d = static_cast<int16_t>(av - static_cast<int16_t>(bd[k]) - off[k]);
        cost[k] = static_cast<uint16_t>(cost[k] + (d < 0 ? -d : d));
      }
    }
  }
}

// The sub-pixel column of the unique interior minimum, or NaN.
double unique_minimum(const Costs& c, double uniqueness, double max_mean_difference, int area) {
  const int n = static_cast<int>(c.cost.size());
  const int best =
      static_cast<int>(std::min_element(c.cost.begin(), c.cost.end()) - c.cost.begin());
  if (best == 0 || best == n - 1) {
    return std::numeric_limits<double>::quiet_NaN();  // the minimum may lie outside the range
  }
  const int b = c.cost[static_cast<std::size_t>(best)];
  if (b > max_mean_difference * area) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  int second = std::numeric_limits<int>::max();
  for (int k = 0; k < n; ++k) {
    if (std::abs(k - best) > 1) {
      second = std::min(second, static_cast<int>(c.cost[static_cast<std::size_t>(k)]));
    }
  }
  if (second != std::numeric_limits<int>::max() && b > uniqueness * second) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double cm = c.cost[static_cast<std::size_t>(best - 1)];
  const double cp = c.cost[static_cast<std::size_t>(best + 1)];
  const double denom = cm - 2.0 * b + cp;
  const double offset = denom > 0.0 ? 0.5 * (cm - cp) / denom : 0.0;
  return c.u_first + best + offset;
}

bool window_fits(const cv::Mat& image, int u, int v, int h) {
  return v - h >= 0 && v + h < image.rows && u - h >= 0 && u + h < image.cols;
}

// The sum of the left window, straight from the pixels (one window per keypoint).
int direct_window_sum(const cv::Mat& image, int u, int v, int h) {
  int sum = 0;
  for (int dy = -h; dy <= h; ++dy) {
    const uint8_t* row = image.ptr<uint8_t>(v + dy) + u - h;
    for (int dx = 0; dx <= 2 * h; ++dx) {
      sum += row[dx];
    }
  }
  return sum;
}

}  // namespace

StereoBlockMatcher::StereoBlockMatcher(const StereoConfig& config)
    : config_(config), costs_(std::make_unique<Costs>()) {}

StereoBlockMatcher::~StereoBlockMatcher() = default;

double StereoBlockMatcher::search_row(const cv::Mat& left, const cv::Mat& right,
                                      const cv::Mat& right_integral, int ul, int vr, int h,
                                      int u_first, int u_last, double uniqueness) {
  u_first = std::max(u_first, h);
  u_last = std::min(u_last, right.cols - 1 - h);
  if (u_last - u_first < 2) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  window_costs(left, right, right_integral, ul, vr, h, u_first, u_last,
               direct_window_sum(left, ul, vr, h), *costs_);
  return unique_minimum(*costs_, uniqueness, config_.block_max_mean_difference,
                        (2 * h + 1) * (2 * h + 1));
}

std::vector<double> StereoBlockMatcher::columns(const Features& left, const cv::Mat& left_image,
                                                const cv::Mat& right_image) {
  // Coarse to fine: the whole disparity range at half resolution (a quarter of the pixels per
  // window, half the disparities), where the uniqueness test is made; then a few columns
  // around it at full resolution for the sub-pixel minimum. The buffers live from frame to
  // frame: no allocation, and no page faults, per frame.
  const StereoConfig& cfg = config_;
  std::vector<double> u_right(left.keypoints.size(), std::numeric_limits<double>::quiet_NaN());
  const int h = cfg.block_half_size;
  const int h_coarse = std::max(1, (h + 1) / 2);
  cv::pyrDown(left_image, left_half_);
  cv::pyrDown(right_image, right_half_);
  cv::integral(right_image, right_integral_, CV_32S);
  cv::integral(right_half_, right_half_integral_, CV_32S);
  constexpr int kFineRadius = 2;  // the half-resolution minimum is within a pixel at full
  for (std::size_t i = 0; i < left.keypoints.size(); ++i) {
    const cv::Point2f& pt = left.keypoints[i].pt;
    const int ul = static_cast<int>(std::lround(pt.x));
    const int vr = static_cast<int>(std::lround(pt.y));
    const int ul2 = static_cast<int>(std::lround(pt.x / 2.0f));
    const int vr2 = static_cast<int>(std::lround(pt.y / 2.0f));
    if (!window_fits(left_image, ul, vr, h) || !window_fits(left_half_, ul2, vr2, h_coarse)) {
      continue;
    }
    // Right columns of the disparity range, one step beyond each end for the interior test.
    const int first = ul2 - static_cast<int>(std::floor(cfg.max_disparity_px / 2)) - 1;
    const int last = ul2 - static_cast<int>(std::ceil(cfg.min_disparity_px / 2)) + 1;
    const double coarse = search_row(left_half_, right_half_, right_half_integral_, ul2, vr2,
                                     h_coarse, first, last, cfg.block_uniqueness);
    if (!std::isfinite(coarse)) {
      continue;
    }
    const int guess = ul - static_cast<int>(std::lround(2.0 * (ul2 - coarse)));
    const double fine = search_row(left_image, right_image, right_integral_, ul, vr, h,
                                   guess - kFineRadius, guess + kFineRadius, 1.0);
    const double disparity = ul - fine;
    if (!std::isfinite(fine) || disparity < cfg.min_disparity_px ||
        disparity > cfg.max_disparity_px) {
      continue;
    }
    // The window is centred on the rounded keypoint: its fractional part is added back.
    u_right[i] = fine + (pt.x - ul);
  }
  return u_right;
}

StereoLandmarks StereoBlockMatcher::match(const Features& left, const cv::Mat& left_image,
                                          const cv::Mat& right_image,
                                          const StereoCamera& calibration,
                                          MonoFeatures* unmatched) {
  const std::vector<double> u_right = columns(left, left_image, right_image);
  const std::vector<double> sigma(u_right.size(), config_.pixel_sigma_px);
  return landmarks_from_matches(left, u_right, sigma, calibration, config_, unmatched);
}

}  // namespace homeward::perception
