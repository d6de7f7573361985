#include "homeward/perception/mlesac.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace homeward::perception {

void MlesacConfig::read(const ConfigNode& n) {
  n.read("min_iterations", min_iterations);
  n.read("max_iterations", max_iterations);
  n.read("confidence", confidence);
  n.read("outlier_extent", outlier_extent);
  n.read("em_iterations", em_iterations);
  n.read("min_sample_spread_m", min_sample_spread_m);
}

void MlesacConfig::validate(const ConfigNode& n) const {
  n.require(max_iterations >= 1, "max_iterations", "must be at least 1");
  n.require(confidence > 0.0 && confidence < 1.0, "confidence", "must be in (0, 1)");
  n.require(outlier_extent > 0.0, "outlier_extent", "must be > 0");
  n.require(em_iterations >= 1, "em_iterations", "must be at least 1");
}

Transform fit_rigid(const std::vector<Correspondence>& c, const std::vector<int>& idx) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero();
  Eigen::Vector3d cb = Eigen::Vector3d::Zero();
  for (int i : idx) {
    ca += c[static_cast<std::size_t>(i)].p_a;
    cb += c[static_cast<std::size_t>(i)].p_b;
  }
  ca /= static_cast<double>(idx.size());
  cb /= static_cast<double>(idx.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    H += (c[static_cast<std::size_t>(i)].p_b - cb) *
         (c[static_cast<std::size_t>(i)].p_a - ca).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d C = svd.matrixV() * D * svd.matrixU().transpose();
  return Transform(C, ca - C * cb);
}

namespace {

struct Score {
  double nll = 0.0;
  double gamma = 0.5;
};

Score score(const std::vector<double>& e2, const MlesacConfig& cfg, std::vector<double>* z) {
  constexpr double kNorm = 0.063493635934240969;  // (2 pi)^(-3/2)
  const double p_out = 1.0 / std::pow(cfg.outlier_extent, 3);
  Score s;
  const std::size_t n = e2.size();
  std::vector<double> p_in(n);
  for (std::size_t i = 0; i < n; ++i) {
    p_in[i] = kNorm * std::exp(-0.5 * std::min(e2[i], 200.0));
  }
  for (int it = 0; it < cfg.em_iterations; ++it) {
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double a = s.gamma * p_in[i];
      sum += a / (a + (1.0 - s.gamma) * p_out);
    }
    s.gamma = std::clamp(sum / static_cast<double>(n), 1e-3, 1.0 - 1e-6);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double a = s.gamma * p_in[i];
    const double b = (1.0 - s.gamma) * p_out;
    s.nll -= std::log(a + b);
    if (z != nullptr) {
      (*z)[i] = a / (a + b);
    }
  }
  return s;
}

}  // namespace

MlesacResult mlesac(const std::vector<Correspondence>& c, const MlesacConfig& cfg,
                    std::mt19937& rng) {
  MlesacResult best;
  const int n = static_cast<int>(c.size());
  if (n < 3) {
    return best;
  }
  std::vector<Eigen::Matrix3d> info(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    info[i] = c[i].cov.inverse();
  }
  std::vector<double> e2(c.size());
  auto residuals = [&](const Transform& T) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3d r = c[i].p_a - T * c[i].p_b;
      e2[i] = r.dot(info[i] * r);
    }
  };
  std::uniform_int_distribution<int> pick(0, n - 1);
  double best_nll = std::numeric_limits<double>::infinity();
  int needed = cfg.max_iterations;  // until a hypothesis gives an inlier estimate
  int it = 0;
  for (; it < needed && it < cfg.max_iterations; ++it) {
    std::vector<int> sample = {pick(rng), pick(rng), pick(rng)};
    if (sample[0] == sample[1] || sample[1] == sample[2] || sample[0] == sample[2]) {
      continue;
    }
    const auto& a = c[static_cast<std::size_t>(sample[0])].p_b;
    const auto& b = c[static_cast<std::size_t>(sample[1])].p_b;
    const auto& d = c[static_cast<std::size_t>(sample[2])].p_b;
    if ((b - a).norm() < cfg.min_sample_spread_m || (d - a).norm() < cfg.min_sample_spread_m ||
        (b - a).cross(d - a).norm() < cfg.min_sample_spread_m * cfg.min_sample_spread_m) {
      continue;  // nearly coincident or collinear: the rotation is not determined
    }
    const Transform T = fit_rigid(c, sample);
    residuals(T);
    const Score s = score(e2, cfg, nullptr);
    if (s.nll < best_nll) {
      best_nll = s.nll;
      best.T_a_b = T;
      best.inlier_fraction = s.gamma;
      best.ok = true;
      // Adaptive stopping: enough samples that one was all-inlier with the given confidence.
      const double w3 = std::pow(s.gamma, 3);
      if (w3 > 1e-9 && w3 < 1.0) {
        needed = std::clamp(
            static_cast<int>(std::ceil(std::log(1.0 - cfg.confidence) / std::log(1.0 - w3))) + 1,
            cfg.min_iterations, cfg.max_iterations);
      }
    }
  }
  best.iterations = it;
  if (!best.ok) {
    return best;
  }
  // Refit on the inliers (posterior inlier probability above one half), twice.
  std::vector<double> z(c.size());
  for (int round = 0; round < 2; ++round) {
    residuals(best.T_a_b);
    const Score s = score(e2, cfg, &z);
    best.negative_log_likelihood = s.nll;
    best.inlier_fraction = s.gamma;
    best.inliers.clear();
    for (int i = 0; i < n; ++i) {
      if (z[static_cast<std::size_t>(i)] > 0.5) {
        best.inliers.push_back(i);
      }
    }
    if (best.inliers.size() < 3) {
      best.ok = false;
      return best;
    }
    best.T_a_b = fit_rigid(c, best.inliers);
  }
  residuals(best.T_a_b);
  score(e2, cfg, &z);
  best.inliers.clear();
  for (int i = 0; i < n; ++i) {
    if (z[static_cast<std::size_t>(i)] > 0.5) {
      best.inliers.push_back(i);
    }
  }
  return best;
}

}  // namespace homeward::perception
