#pragma once
// Feature extraction behind an interface, so that a GPU back end can replace it (the paper uses
// GPU SURF). ORB by default, SIFT as an option, on 8-bit grayscale. Keypoints are spread over
// the image by bucketing: the image is cut into a grid and each cell keeps its strongest
// responses, so that no textured region takes the whole budget (Kitt et al. 2010 do the same).

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "homeward/common/config.hpp"

namespace homeward::perception {

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // one row per keypoint: CV_8U (ORB) or CV_32F (SIFT)
};

struct FeatureConfig {
  std::string type = "orb";  // orb | sift
  int max_features = 1200;
  int grid_cols = 8;
  int grid_rows = 4;
  int fast_threshold = 12;  // ORB's FAST threshold (lower finds more on weak texture)
  int levels = 4;           // image pyramid levels
  double scale_factor = 1.3;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;
  virtual Features extract(const cv::Mat& gray) = 0;
  /// Without bucketing and with twice the budget: for the right image of a stereo pair, whose
  /// features must include the partners of the left image's, wherever the grid put those.
  virtual Features extract_candidates(const cv::Mat& gray) = 0;
  /// The Hamming norm for binary descriptors, L2 for float ones.
  virtual int norm_type() const = 0;
};

std::unique_ptr<FeatureExtractor> make_feature_extractor(const FeatureConfig& config);

/// Keeps at most per_cell keypoints (strongest response first) in each grid cell. Returns the
/// indices kept, in no particular order.
std::vector<int> bucket(const std::vector<cv::KeyPoint>& keypoints, cv::Size image, int cols,
                        int rows, int per_cell);

}  // namespace homeward::perception
