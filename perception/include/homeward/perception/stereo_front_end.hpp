#pragma once
// VO's front end behind one interface, the part a GPU can take whole (the paper ran GPU SURF):
// features and descriptors of the left image, their stereo partners in the right image, and
// descriptor matching, all pixels and descriptors in, landmarks and index pairs out. The CPU
// implementation (ORB keypoints from one FAST pyramid, block matching along the rows, popcount
// matching) is built everywhere and is the default; a CUDA implementation would be a second
// subclass, built only where CMake finds CUDA, chosen by the same factory.

#include <memory>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "homeward/common/stereo_camera.hpp"
#include "homeward/perception/descriptor_matching.hpp"
#include "homeward/perception/features.hpp"
#include "homeward/perception/stereo_landmarks.hpp"

namespace homeward::perception {

struct FrontEndTiming {
  double extraction_left_ms = 0.0;
  double extraction_right_ms = 0.0;  // zero where the right image is block-matched
  double stereo_ms = 0.0;
};

class StereoFrontEnd {
 public:
  virtual ~StereoFrontEnd() = default;
  /// Stereo landmarks of a rectified pair; the left features without a stereo partner go to
  /// unmatched (when given).
  virtual StereoLandmarks landmarks(const cv::Mat& left, const cv::Mat& right,
                                    const StereoCamera& calibration, MonoFeatures* unmatched,
                                    FrontEndTiming& timing) = 0;
  /// Descriptor matches (reference index, current index): among all pairs, or only near the
  /// predicted positions when search is given.
  virtual std::vector<std::pair<int, int>> match(const cv::Mat& reference, const cv::Mat& current,
                                                 const MatchCriteria& criteria,
                                                 const GuidedSearch* search) = 0;
  /// cv::NORM_HAMMING for binary descriptors, cv::NORM_L2 for float ones.
  virtual int norm_type() const = 0;
};

/// The CPU front end for these feature and stereo settings.
std::unique_ptr<StereoFrontEnd> make_cpu_front_end(const FeatureConfig& features,
                                                   const StereoConfig& stereo);

}  // namespace homeward::perception
