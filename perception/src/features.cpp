#include "homeward/perception/features.hpp"

#include <algorithm>
#include <numeric>

#include <opencv2/features2d.hpp>

namespace homeward::perception {

void FeatureConfig::read(const ConfigNode& n) {
  n.read("type", type);
  n.read("max_features", max_features);
  n.read("grid_cols", grid_cols);
  n.read("grid_rows", grid_rows);
  n.read("fast_threshold", fast_threshold);
  n.read("levels", levels);
  n.read("scale_factor", scale_factor);
}

void FeatureConfig::validate(const ConfigNode& n) const {
  n.require(type == "orb" || type == "sift", "type", "must be orb or sift");
  n.require(max_features >= 50, "max_features", "must be at least 50");
  n.require(grid_cols >= 1 && grid_rows >= 1, "grid_cols", "the grid needs at least one cell");
  n.require(levels >= 1 && levels <= 12, "levels", "must be in [1, 12]");
  n.require(scale_factor > 1.0 && scale_factor <= 2.0, "scale_factor", "must be in (1, 2]");
}

std::vector<int> bucket(const std::vector<cv::KeyPoint>& keypoints, cv::Size image, int cols,
                        int rows, int per_cell) {
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(cols * rows));
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    const auto& p = keypoints[static_cast<std::size_t>(i)].pt;
    const int cx = std::clamp(static_cast<int>(p.x * cols / image.width), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(p.y * rows / image.height), 0, rows - 1);
    cells[static_cast<std::size_t>(cy * cols + cx)].push_back(i);
  }
  std::vector<int> kept;
  for (auto& cell : cells) {
    const auto n = std::min<std::size_t>(cell.size(), static_cast<std::size_t>(per_cell));
    std::partial_sort(cell.begin(), cell.begin() + static_cast<long>(n), cell.end(),
                      [&keypoints](int a, int b) {
                        return keypoints[static_cast<std::size_t>(a)].response >
                               keypoints[static_cast<std::size_t>(b)].response;
                      });
    kept.insert(kept.end(), cell.begin(), cell.begin() + static_cast<long>(n));
  }
  return kept;
}

namespace {

class BucketedExtractor final : public FeatureExtractor {
 public:
  explicit BucketedExtractor(const FeatureConfig& c) : config_(c) {
    if (c.type == "sift") {
      detector_ = cv::SIFT::create(c.max_features * 3);
      norm_ = cv::NORM_L2;
    } else {
      // Detect three times the budget, then let the grid choose: bucketing needs candidates.
      detector_ = cv::ORB::create(c.max_features * 3, static_cast<float>(c.scale_factor), c.levels,
                                  19, 0, 2, cv::ORB::FAST_SCORE, 31, c.fast_threshold);
      norm_ = cv::NORM_HAMMING;
    }
  }

  Features extract(const cv::Mat& gray) override {
    std::vector<cv::KeyPoint> all;
    detector_->detect(gray, all);
    const int cells = config_.grid_cols * config_.grid_rows;
    const int per_cell = std::max(1, config_.max_features / cells);
    const auto kept = bucket(all, gray.size(), config_.grid_cols, config_.grid_rows, per_cell);
    Features f;
    f.keypoints.reserve(kept.size());
    for (int i : kept) {
      f.keypoints.push_back(all[static_cast<std::size_t>(i)]);
    }
    detector_->compute(gray, f.keypoints, f.descriptors);
    return f;
  }
  Features extract_candidates(const cv::Mat& gray) override {
    Features f;
    detector_->detect(gray, f.keypoints);
    if (static_cast<int>(f.keypoints.size()) > 2 * config_.max_features) {
      cv::KeyPointsFilter::retainBest(f.keypoints, 2 * config_.max_features);
    }
    detector_->compute(gray, f.keypoints, f.descriptors);
    return f;
  }
  int norm_type() const override { return norm_; }

 private:
  FeatureConfig config_;
  cv::Ptr<cv::Feature2D> detector_;
  int norm_ = cv::NORM_HAMMING;
};

}  // namespace

std::unique_ptr<FeatureExtractor> make_feature_extractor(const FeatureConfig& config) {
  return std::make_unique<BucketedExtractor>(config);
}

}  // namespace homeward::perception
