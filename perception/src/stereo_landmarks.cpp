#include "homeward/perception/stereo_landmarks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "homeward/perception/descriptor_matching.hpp"

namespace homeward::perception {

void StereoConfig::read(const ConfigNode& n) {
  n.read("method", method);
  n.read("block_half_size", block_half_size);
  n.read("block_uniqueness", block_uniqueness);
  n.read("block_max_mean_difference", block_max_mean_difference);
  n.read("min_disparity_px", min_disparity_px);
  n.read("max_disparity_px", max_disparity_px);
  n.read("max_row_error_px", max_row_error_px);
  n.read("max_descriptor_distance", max_descriptor_distance);
  n.read("ratio", ratio);
  n.read("pixel_sigma_px", pixel_sigma_px);
  n.read("max_depth_m", max_depth_m);
  n.read("subpixel", subpixel);
}

void StereoConfig::validate(const ConfigNode& n) const {
  n.require(method == "block" || method == "descriptor", "method", "must be block or descriptor");
  n.require(block_half_size >= 1 && block_half_size <= 4, "block_half_size",
            "must be in [1, 4] (a 9x9 window's cost fits 16 bits)");
  n.require(block_uniqueness > 0.0 && block_uniqueness <= 1.0, "block_uniqueness",
            "must be in (0, 1]");
  n.require(block_max_mean_difference > 0.0, "block_max_mean_difference", "must be > 0");
  n.require(min_disparity_px > 0.0 && max_disparity_px > min_disparity_px, "max_disparity_px",
            "need 0 < min_disparity_px < max_disparity_px");
  n.require(max_row_error_px > 0.0, "max_row_error_px", "must be > 0");
  n.require(ratio > 0.0 && ratio <= 1.0, "ratio", "must be in (0, 1]");
  n.require(pixel_sigma_px > 0.0, "pixel_sigma_px", "must be > 0");
  n.require(max_depth_m > 0.0, "max_depth_m", "must be > 0");
}

bool triangulate(const StereoCamera& c, double u, double v, double u_right, double sigma,
                 Eigen::Vector3d& p, Eigen::Matrix3d& cov) {
  const double d = u - u_right;
  if (!(d > 0.0)) {
    return false;
  }
  const double fb = c.fx * c.baseline_m;
  const double z = fb / d;
  const double x = (u - c.cx) * z / c.fx;
  const double y = (v - c.cy) * z / c.fy;
  p = Eigen::Vector3d(x, y, z);
  // J = d(x, y, z) / d(u, v, u_right): the disparity shares u's noise, so the three measured
  // coordinates, not (u, v, d), are the independent ones.
  Eigen::Matrix3d J;
  J << z / c.fx - x / d, 0.0, x / d,  //
      -y / d, z / c.fy, y / d,        //
      -z / d, 0.0, z / d;
  cov = (sigma * sigma) * J * J.transpose();
  return true;
}

namespace {

double distance(const cv::Mat& a, int i, const cv::Mat& b, int j, int norm) {
  if (norm == cv::NORM_HAMMING && a.cols % 8 == 0) {
    return hamming_distance(a.ptr<uint8_t>(i), b.ptr<uint8_t>(j), a.cols);
  }
  return cv::norm(a.row(i), b.row(j), norm);
}

}  // namespace

double refine_disparity(const cv::Mat& left, const cv::Mat& right, double u_left, double v,
                        double u_right_guess, int half, int radius) {
  const int ul = static_cast<int>(std::lround(u_left));
  const int vr = static_cast<int>(std::lround(v));
  const int ur0 = static_cast<int>(std::lround(u_right_guess));
  if (vr - half < 0 || vr + half >= left.rows || ul - half < 0 || ul + half >= left.cols ||
      ur0 - radius - half < 0 || ur0 + radius + half >= right.cols) {
    return u_right_guess;
  }
  // The left block is centred on the rounded keypoint; the fractional part is added back.
  const double frac = u_left - ul;
  std::array<double, 16> sad{};
  const int n = 2 * radius + 1;
  for (int k = 0; k < n; ++k) {
    const int ur = ur0 - radius + k;
    int sum = 0;
    for (int dy = -half; dy <= half; ++dy) {
      const uint8_t* a = left.ptr<uint8_t>(vr + dy) + ul - half;
      const uint8_t* b = right.ptr<uint8_t>(vr + dy) + ur - half;
      for (int dx = 0; dx <= 2 * half; ++dx) {
        sum += std::abs(static_cast<int>(a[dx]) - static_cast<int>(b[dx]));
      }
    }
    sad[static_cast<std::size_t>(k)] = sum;
  }
  int best = 0;
  for (int k = 1; k < n; ++k) {
    if (sad[static_cast<std::size_t>(k)] < sad[static_cast<std::size_t>(best)]) {
      best = k;
    }
  }
  if (best == 0 || best == n - 1) {
    return u_right_guess;  // no interior minimum: keep the descriptor match
  }
  const double a = sad[static_cast<std::size_t>(best - 1)];
  const double b = sad[static_cast<std::size_t>(best)];
  const double c = sad[static_cast<std::size_t>(best + 1)];
  const double denom = a - 2.0 * b + c;
  const double offset = denom > 0.0 ? 0.5 * (a - c) / denom : 0.0;
  return ur0 - radius + best + offset + frac;
}

StereoLandmarks landmarks_from_matches(const Features& left, const std::vector<double>& u_right,
                                       const std::vector<double>& sigma,
                                       const StereoCamera& calibration, const StereoConfig& cfg,
                                       MonoFeatures* unmatched) {
  StereoLandmarks out;
  std::vector<uint8_t> used(left.keypoints.size(), 0);
  std::vector<int> rows_taken;
  for (std::size_t i = 0; i < left.keypoints.size(); ++i) {
    const auto& kl = left.keypoints[i];
    Eigen::Vector3d p;
    Eigen::Matrix3d cov;
    if (!std::isfinite(u_right[i]) ||
        !triangulate(calibration, kl.pt.x, kl.pt.y, u_right[i], sigma[i], p, cov) ||
        p.z() > cfg.max_depth_m) {
      continue;
    }
    out.points.push_back(p);
    out.covariances.push_back(cov);
    out.left_px.emplace_back(kl.pt.x, kl.pt.y);
    out.right_u.push_back(u_right[i]);
    out.octave.push_back(kl.octave);
    out.from_motion.push_back(0);
    rows_taken.push_back(static_cast<int>(i));
    used[i] = 1;
  }
  if (unmatched != nullptr) {
    std::vector<int> rest;
    for (std::size_t i = 0; i < used.size(); ++i) {
      if (used[i] == 0) {
        rest.push_back(static_cast<int>(i));
      }
    }
    unmatched->px.clear();
    unmatched->octave.clear();
    unmatched->descriptors =
        cv::Mat(static_cast<int>(rest.size()), left.descriptors.cols, left.descriptors.type());
    for (int k = 0; k < static_cast<int>(rest.size()); ++k) {
      const int i = rest[static_cast<std::size_t>(k)];
      const auto& kp = left.keypoints[static_cast<std::size_t>(i)];
      unmatched->px.emplace_back(kp.pt.x, kp.pt.y);
      unmatched->octave.push_back(kp.octave);
      left.descriptors.row(i).copyTo(unmatched->descriptors.row(k));
    }
  }
  out.descriptors =
      cv::Mat(static_cast<int>(rows_taken.size()), left.descriptors.cols, left.descriptors.type());
  for (int k = 0; k < static_cast<int>(rows_taken.size()); ++k) {
    left.descriptors.row(rows_taken[static_cast<std::size_t>(k)]).copyTo(out.descriptors.row(k));
  }
  return out;
}

StereoLandmarks match_stereo(const Features& left, const Features& right,
                             const StereoCamera& calibration, const StereoConfig& cfg, int norm,
                             const cv::Mat& left_image, const cv::Mat& right_image,
                             MonoFeatures* unmatched) {
  std::vector<double> u_right(left.keypoints.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<double> sigma(left.keypoints.size(), cfg.pixel_sigma_px);
  if (left.keypoints.empty() || right.keypoints.empty()) {
    return landmarks_from_matches(left, u_right, sigma, calibration, cfg, unmatched);
  }
  // Rows of the right image, so that each left point looks only along its epipolar band.
  int max_row = 0;
  for (const auto& k : right.keypoints) {
    max_row = std::max(max_row, static_cast<int>(k.pt.y));
  }
  std::vector<std::vector<int>> by_row(static_cast<std::size_t>(max_row) + 1);
  for (int j = 0; j < static_cast<int>(right.keypoints.size()); ++j) {
    by_row[static_cast<std::size_t>(right.keypoints[static_cast<std::size_t>(j)].pt.y)].push_back(
        j);
  }
  const double threshold = norm == cv::NORM_HAMMING ? cfg.max_descriptor_distance : 250.0;
  for (int i = 0; i < static_cast<int>(left.keypoints.size()); ++i) {
    const auto& kl = left.keypoints[static_cast<std::size_t>(i)];
    // Keypoints found at coarser pyramid levels are located less precisely: widen the band.
    const double row_error = cfg.max_row_error_px * std::pow(1.3, kl.octave);
    const int r0 = std::max(0, static_cast<int>(std::floor(kl.pt.y - row_error)));
    const int r1 = std::min(max_row, static_cast<int>(std::ceil(kl.pt.y + row_error)));
    double best = std::numeric_limits<double>::max();
    double second = best;
    int best_j = -1;
    for (int r = r0; r <= r1; ++r) {
      for (int j : by_row[static_cast<std::size_t>(r)]) {
        const auto& kr = right.keypoints[static_cast<std::size_t>(j)];
        const double d = kl.pt.x - kr.pt.x;
        if (d < cfg.min_disparity_px || d > cfg.max_disparity_px ||
            std::abs(kr.pt.y - kl.pt.y) > row_error || std::abs(kr.octave - kl.octave) > 1) {
          continue;
        }
        const double dist = distance(left.descriptors, i, right.descriptors, j, norm);
        if (dist < best) {
          second = best;
          best = dist;
          best_j = j;
        } else if (dist < second) {
          second = dist;
        }
      }
    }
    if (best_j < 0 || best > threshold || best > cfg.ratio * second) {
      continue;
    }
    const auto ui = static_cast<std::size_t>(i);
    u_right[ui] = right.keypoints[static_cast<std::size_t>(best_j)].pt.x;
    // Pixel noise grows with the pyramid level the feature was found at, unless block
    // matching measured the disparity at full resolution.
    sigma[ui] = cfg.pixel_sigma_px * std::pow(1.2, kl.octave);
    if (cfg.subpixel && !left_image.empty()) {
      const double refined =
          refine_disparity(left_image, right_image, kl.pt.x, kl.pt.y, u_right[ui]);
      if (refined != u_right[ui] && std::abs(refined - u_right[ui]) < 3.0) {
        u_right[ui] = refined;
        sigma[ui] = cfg.pixel_sigma_px;
      }
    }
  }
  return landmarks_from_matches(left, u_right, sigma, calibration, cfg, unmatched);
}

}  // namespace homeward::perception
