#pragma once
// Descriptor matching: nearest and second-nearest neighbour with Lowe's ratio test and an
// absolute distance bound, then one current feature per reference feature (the closest).
// Binary descriptors (ORB) are compared with a popcount loop over 64-bit words, which for the
// 32-byte rows ORB gives runs several times faster than OpenCV's general BFMatcher; float
// descriptors (SIFT) go to BFMatcher. The guided form compares a current feature only with the
// reference features predicted within a radius of it (the motion prior's projection): the
// search falls from all pairs to a few candidates each.

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace homeward::perception {

/// Hamming distance of two binary descriptors of `bytes` bytes (a multiple of 8).
int hamming_distance(const uint8_t* a, const uint8_t* b, int bytes);

struct MatchCriteria {
  int norm_type = cv::NORM_HAMMING;  // NORM_HAMMING (ORB) or NORM_L2 (SIFT)
  double ratio = 0.8;                // best / second best
  double max_distance = 64.0;
};

/// All pairs. Returns (reference index, current index), sorted by reference index.
std::vector<std::pair<int, int>> match_descriptors(const cv::Mat& reference, const cv::Mat& current,
                                                   const MatchCriteria& criteria);

/// Where the reference features are expected in the current image; a non-finite entry (behind
/// the camera, unknown) is never a candidate.
struct GuidedSearch {
  const std::vector<Eigen::Vector2f>* reference_px = nullptr;  // one per reference row
  const std::vector<Eigen::Vector2f>* current_px = nullptr;    // one per current row
  float radius_px = 40.0f;
  int image_width = 0;
  int image_height = 0;
};

/// As match_descriptors, comparing each current feature only with the reference features whose
/// predicted position lies within radius_px of it. Binary descriptors only.
std::vector<std::pair<int, int>> match_descriptors_near(const cv::Mat& reference,
                                                        const cv::Mat& current,
                                                        const MatchCriteria& criteria,
                                                        const GuidedSearch& search);

}  // namespace homeward::perception
