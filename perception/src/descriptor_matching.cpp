#include "homeward/perception/descriptor_matching.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include <opencv2/features2d.hpp>

namespace homeward::perception {
namespace {

// The two nearest reference rows to one current row, as distances and the best's index.
struct Nearest {
  int best = std::numeric_limits<int>::max();
  int second = std::numeric_limits<int>::max();
  int index = -1;

  void offer(int distance, int i) {
    if (distance < best) {
      second = best;
      best = distance;
      index = i;
    } else if (distance < second) {
      second = distance;
    }
  }
  bool passes(const MatchCriteria& c) const {
    return index >= 0 && best <= c.max_distance &&
           (second == std::numeric_limits<int>::max() || best <= c.ratio * second);
  }
};

// One reference feature is claimed by at most one current feature: the closest one.
class Owners {
 public:
  explicit Owners(int references)
      : owner_(static_cast<std::size_t>(references), -1),
        distance_(static_cast<std::size_t>(references), std::numeric_limits<int>::max()) {}
  void claim(int reference, int current, int distance) {
    const auto r = static_cast<std::size_t>(reference);
    if (distance < distance_[r]) {
      distance_[r] = distance;
      owner_[r] = current;
    }
  }
  std::vector<std::pair<int, int>> pairs() const {
    std::vector<std::pair<int, int>> out;
    for (std::size_t r = 0; r < owner_.size(); ++r) {
      if (owner_[r] >= 0) {
        out.emplace_back(static_cast<int>(r), owner_[r]);
      }
    }
    return out;
  }

 private:
  std::vector<int> owner_;
  std::vector<int> distance_;
};

std::vector<std::pair<int, int>> match_float(const cv::Mat& reference, const cv::Mat& current,
                                             const MatchCriteria& c) {
  cv::BFMatcher matcher(c.norm_type, false);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(current, reference, knn, 2);
  Owners owners(reference.rows);
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance > c.max_distance || m[0].distance > c.ratio * m[1].distance) {
      continue;
    }
    // Float distances ranked on a fine integer scale, so both forms share the owner rule.
    owners.claim(m[0].trainIdx, m[0].queryIdx, static_cast<int>(m[0].distance * 1024.0f));
  }
  return owners.pairs();
}

}  // namespace

// x86-64's baseline has no popcount instruction (std::popcount becomes a libgcc call there):
// the matching loops are cloned for CPUs with it and chosen at load time (GCC's target_clones).
// Not under ThreadSanitizer: the clones' resolver runs during relocation, before TSan's runtime
// is up, and its instrumented code crashes the process at load.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define HOMEWARD_POPCOUNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define HOMEWARD_POPCOUNT_CLONES
#endif

namespace {

inline int hamming32(const uint8_t* a, const uint8_t* b, int bytes) {
  int d = 0;
  for (int k = 0; k < bytes; k += 8) {
    uint64_t x = 0, y = 0;
    std::memcpy(&x, a + k, 8);
    std::memcpy(&y, b + k, 8);
    d += std::popcount(x ^ y);
  }
  return d;
}

}  // namespace

HOMEWARD_POPCOUNT_CLONES int hamming_distance(const uint8_t* a, const uint8_t* b, int bytes) {
  return hamming32(a, b, bytes);
}

HOMEWARD_POPCOUNT_CLONES std::vector<std::pair<int, int>> match_descriptors(
    const cv::Mat& reference, const cv::Mat& current, const MatchCriteria& c) {
  if (reference.empty() || current.empty() || reference.rows < 2) {
    return {};
  }
  if (c.norm_type != cv::NORM_HAMMING || reference.cols % 8 != 0) {
    return match_float(reference, current, c);
  }
  Owners owners(reference.rows);
  const int bytes = reference.cols;
  for (int q = 0; q < current.rows; ++q) {
    const uint8_t* a = current.ptr<uint8_t>(q);
    Nearest n;
    for (int r = 0; r < reference.rows; ++r) {
      n.offer(hamming32(a, reference.ptr<uint8_t>(r), bytes), r);
    }
    if (n.passes(c)) {
      owners.claim(n.index, q, n.best);
    }
  }
  return owners.pairs();
}

HOMEWARD_POPCOUNT_CLONES std::vector<std::pair<int, int>> match_descriptors_near(
    const cv::Mat& reference, const cv::Mat& current, const MatchCriteria& c,
    const GuidedSearch& s) {
  if (reference.empty() || current.empty()) {
    return {};
  }
  // The predicted reference positions in a grid of radius-sized cells: a current feature looks
  // in its own cell and the eight around it.
  const float cell = std::max(1.0f, s.radius_px);
  const int cols = std::max(1, static_cast<int>(std::ceil(s.image_width / cell)));
  const int rows = std::max(1, static_cast<int>(std::ceil(s.image_height / cell)));
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(cols * rows));
  const auto& ref_px = *s.reference_px;
  for (int r = 0; r < reference.rows; ++r) {
    const Eigen::Vector2f& p = ref_px[static_cast<std::size_t>(r)];
    if (!p.allFinite() || p.x() < -cell || p.y() < -cell || p.x() >= s.image_width + cell ||
        p.y() >= s.image_height + cell) {
      continue;
    }
    const int gx = std::clamp(static_cast<int>(p.x() / cell), 0, cols - 1);
    const int gy = std::clamp(static_cast<int>(p.y() / cell), 0, rows - 1);
    grid[static_cast<std::size_t>(gy * cols + gx)].push_back(r);
  }
  Owners owners(reference.rows);
  const float r2 = s.radius_px * s.radius_px;
  const int bytes = reference.cols;
  for (int q = 0; q < current.rows; ++q) {
    const Eigen::Vector2f& p = (*s.current_px)[static_cast<std::size_t>(q)];
    const int gx = std::clamp(static_cast<int>(p.x() / cell), 0, cols - 1);
    const int gy = std::clamp(static_cast<int>(p.y() / cell), 0, rows - 1);
    const uint8_t* a = current.ptr<uint8_t>(q);
    Nearest n;
    for (int y = std::max(0, gy - 1); y <= std::min(rows - 1, gy + 1); ++y) {
      for (int x = std::max(0, gx - 1); x <= std::min(cols - 1, gx + 1); ++x) {
        for (int r : grid[static_cast<std::size_t>(y * cols + x)]) {
          if ((ref_px[static_cast<std::size_t>(r)] - p).squaredNorm() <= r2) {
            n.offer(hamming32(a, reference.ptr<uint8_t>(r), bytes), r);
          }
        }
      }
    }
    if (n.passes(c)) {
      owners.claim(n.index, q, n.best);
    }
  }
  return owners.pairs();
}

}  // namespace homeward::perception
