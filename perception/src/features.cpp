#include "homeward/perception/features.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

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

constexpr int kPatchSize = 31;      // ORB's rBRIEF patch
constexpr int kEdgeThreshold = 19;  // ORB's border, in pixels of each level

// The orientation of a keypoint by the intensity centroid (Rosin 1999; Rublee et al. 2011,
// eq. 2-3): theta = atan2(m01, m10) over a disc of radius 15 around it, in degrees as
// cv::KeyPoint holds it.
float intensity_centroid_angle(const cv::Mat& level, cv::Point2f pt) {
  constexpr int kRadius = kPatchSize / 2;
  const int cx = cvRound(pt.x), cy = cvRound(pt.y);
  int m01 = 0, m10 = 0;
  for (int dy = -kRadius; dy <= kRadius; ++dy) {
    const int half = static_cast<int>(std::sqrt(kRadius * kRadius + 0.5 - dy * dy));
    const uint8_t* row = level.ptr<uint8_t>(cy + dy) + cx;
    for (int dx = -half; dx <= half; ++dx) {
      const int v = row[dx];
      m10 += dx * v;
      m01 += dy * v;
    }
  }
  return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
}

// ORB's keypoints without ORB's second pass: FAST on each level of one pyramid, the strongest
// of each level kept to ORB's geometric quota (more at fine levels); the keypoints the grid
// keeps are then oriented by the intensity centroid and described. cv::ORB::detect followed by
// compute orients every candidate, three times as many as are kept.
class BucketedExtractor final : public FeatureExtractor {
 public:
  explicit BucketedExtractor(const FeatureConfig& c) : config_(c) {
    if (c.type == "sift") {
      detector_ = cv::SIFT::create(c.max_features * 3);
      norm_ = cv::NORM_L2;
    } else {
      detector_ =
          cv::ORB::create(c.max_features * 3, static_cast<float>(c.scale_factor), c.levels,
                          kEdgeThreshold, 0, 2, cv::ORB::FAST_SCORE, kPatchSize, c.fast_threshold);
      level_describer_ =
          cv::ORB::create(c.max_features * 3, static_cast<float>(c.scale_factor), 1, kEdgeThreshold,
                          0, 2, cv::ORB::FAST_SCORE, kPatchSize, c.fast_threshold);
      norm_ = cv::NORM_HAMMING;
    }
  }

  Features extract(const cv::Mat& gray) override {
    // Detect three times the budget, then let the grid choose: bucketing needs candidates.
    std::vector<cv::KeyPoint> all = candidates(gray, 3 * config_.max_features);
    const int cells = config_.grid_cols * config_.grid_rows;
    const int per_cell = std::max(1, config_.max_features / cells);
    const auto kept = bucket(all, gray.size(), config_.grid_cols, config_.grid_rows, per_cell);
    Features f;
    f.keypoints.reserve(kept.size());
    for (int i : kept) {
      f.keypoints.push_back(all[static_cast<std::size_t>(i)]);
    }
    describe(gray, f);
    return f;
  }
  Features extract_candidates(const cv::Mat& gray) override {
    Features f;
    f.keypoints = candidates(gray, 3 * config_.max_features);
    if (static_cast<int>(f.keypoints.size()) > 2 * config_.max_features) {
      cv::KeyPointsFilter::retainBest(f.keypoints, 2 * config_.max_features);
    }
    describe(gray, f);
    return f;
  }
  int norm_type() const override { return norm_; }

 private:
  std::vector<cv::KeyPoint> candidates(const cv::Mat& gray, int budget) {
    std::vector<cv::KeyPoint> out;
    if (norm_ != cv::NORM_HAMMING) {
      detector_->detect(gray, out);
      return out;
    }
    build_pyramid(gray);
    const double factor = 1.0 / config_.scale_factor;
    const int levels = static_cast<int>(pyramid_.size());
    double quota = budget * (1.0 - factor) / (1.0 - std::pow(factor, levels));
    int left = budget;
    std::vector<cv::KeyPoint> level_points;
    for (int l = 0; l < levels; ++l) {
      const int n = l == levels - 1 ? std::max(0, left) : std::min(left, cvRound(quota));
      left -= n;
      quota *= factor;
      const cv::Mat& img = pyramid_[static_cast<std::size_t>(l)];
      level_points.clear();
      cv::FAST(img, level_points, config_.fast_threshold, true);
      cv::KeyPointsFilter::runByImageBorder(level_points, img.size(), kEdgeThreshold);
      cv::KeyPointsFilter::retainBest(level_points, n);
      const float scale = static_cast<float>(std::pow(config_.scale_factor, l));
      for (cv::KeyPoint k : level_points) {
        k.octave = l;
        k.size = kPatchSize * scale;
        k.pt *= scale;
        out.push_back(k);
      }
    }
    return out;
  }

  void build_pyramid(const cv::Mat& gray) {
    pyramid_.resize(static_cast<std::size_t>(config_.levels));
    pyramid_[0] = gray;
    for (int l = 1; l < config_.levels; ++l) {
      const double scale = std::pow(config_.scale_factor, l);
      const cv::Size size(cvRound(gray.cols / scale), cvRound(gray.rows / scale));
      // Chained and bit-exact, as cv::ORB builds its own: rBRIEF is then computed on the very
      // levels FAST ran on (describe), without ORB building the pyramid a second time.
      cv::resize(pyramid_[static_cast<std::size_t>(l - 1)], pyramid_[static_cast<std::size_t>(l)],
                 size, 0, 0, cv::INTER_LINEAR_EXACT);
    }
  }

  // Orientation (for the keypoints kept only) and rBRIEF descriptors.
  void describe(const cv::Mat& gray, Features& f) {
    if (norm_ != cv::NORM_HAMMING) {
      detector_->compute(gray, f.keypoints, f.descriptors);
      return;
    }
    for (cv::KeyPoint& k : f.keypoints) {
      const float scale = static_cast<float>(std::pow(config_.scale_factor, k.octave));
      k.angle = intensity_centroid_angle(pyramid_[static_cast<std::size_t>(k.octave)],
                                         k.pt * (1.0f / scale));
    }
    describe_by_level(f);
  }

  // rBRIEF level by level on the pyramid FAST ran on, by a one-level ORB: bit for bit what
  // cv::ORB::compute gives over the whole image, whose own pyramid (the same resizes) cost 0.6 ms
  // of a 1226x370 frame. Each keypoint is taken to its level's pixels and back by its index.
  void describe_by_level(Features& f) {
    const int n = static_cast<int>(f.keypoints.size());
    f.descriptors.create(n, 32, CV_8U);
    std::vector<uint8_t> described(static_cast<std::size_t>(n), 0);
    std::vector<cv::KeyPoint> level_points;
    cv::Mat level_descriptors;
    for (int l = 0; l < static_cast<int>(pyramid_.size()); ++l) {
      const float to_level = static_cast<float>(1.0 / std::pow(config_.scale_factor, l));
      level_points.clear();
      for (int i = 0; i < n; ++i) {
        cv::KeyPoint k = f.keypoints[static_cast<std::size_t>(i)];
        if (k.octave == l) {
          k.pt *= to_level;
          k.octave = 0;
          k.size = kPatchSize;
          k.class_id = i;
          level_points.push_back(k);
        }
      }
      if (level_points.empty()) {
        continue;
      }
      level_describer_->compute(pyramid_[static_cast<std::size_t>(l)], level_points,
                                level_descriptors);
      for (int j = 0; j < static_cast<int>(level_points.size()); ++j) {
        const int i = level_points[static_cast<std::size_t>(j)].class_id;
        level_descriptors.row(j).copyTo(f.descriptors.row(i));
        described[static_cast<std::size_t>(i)] = 1;
      }
    }
    keep_described(f, described);
  }

  // ORB drops a keypoint it cannot describe (none here: FAST's were kept inside the same border
  // of their level); the keypoints and rows then stay paired.
  static void keep_described(Features& f, const std::vector<uint8_t>& described) {
    if (std::all_of(described.begin(), described.end(), [](uint8_t d) { return d != 0; })) {
      return;
    }
    Features kept;
    for (std::size_t i = 0; i < described.size(); ++i) {
      if (described[i] != 0) {
        kept.keypoints.push_back(f.keypoints[i]);
        kept.descriptors.push_back(f.descriptors.row(static_cast<int>(i)));
      }
    }
    f = std::move(kept);
  }

  FeatureConfig config_;
  cv::Ptr<cv::Feature2D> detector_;
  cv::Ptr<cv::Feature2D> level_describer_;  // ORB on one level: rBRIEF for describe_by_level
  int norm_ = cv::NORM_HAMMING;
  std::vector<cv::Mat> pyramid_;
};

}  // namespace

std::unique_ptr<FeatureExtractor> make_feature_extractor(const FeatureConfig& config) {
  return std::make_unique<BucketedExtractor>(config);
}

}  // namespace homeward::perception
