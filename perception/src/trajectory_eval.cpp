#include "homeward/perception/trajectory_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <Eigen/SVD>

namespace homeward::perception {

std::vector<StampedPose> read_tum(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  std::vector<StampedPose> out;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.empty() || line[0] == '#') {
      continue;
    }
    std::istringstream s(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(s >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) {
      throw std::runtime_error(path + ":" + std::to_string(line_number) +
                               ": expected 't tx ty tz qx qy qz qw'");
    }
    out.push_back(
        StampedPose{t, Transform(Eigen::Quaterniond(qw, qx, qy, qz), Eigen::Vector3d(x, y, z))});
  }
  return out;
}

std::vector<Transform> read_kitti_poses(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  std::vector<Transform> out;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.empty()) {
      continue;
    }
    std::istringstream s(line);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 12; ++i) {
      if (!(s >> T(i / 4, i % 4))) {
        throw std::runtime_error(path + ":" + std::to_string(line_number) +
                                 ": expected 12 numbers");
      }
    }
    out.emplace_back(T);
  }
  return out;
}

void write_tum(std::ostream& out, const std::vector<double>& times_s,
               const std::vector<Transform>& poses) {
  for (std::size_t i = 0; i < poses.size() && i < times_s.size(); ++i) {
    const Transform& T = poses[i];
    const Eigen::Quaterniond q = T.quaternion();
    char line[256];
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", times_s[i],
                  T.r().x(), T.r().y(), T.r().z(), q.x(), q.y(), q.z(), q.w());
    out << line;
  }
}

DriftStats drift(const std::vector<Transform>& est, const std::vector<Transform>& gt) {
  if (est.size() != gt.size() || est.empty()) {
    throw std::runtime_error("drift: the trajectories differ in length (" +
                             std::to_string(est.size()) + " and " + std::to_string(gt.size()) +
                             " poses)");
  }
  DriftStats d;
  double sq = 0.0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (i > 0) {
      d.path_length_m += (gt[i].r() - gt[i - 1].r()).norm();
    }
    sq += (est[i].r() - gt[i].r()).squaredNorm();
  }
  d.end_error_m = (est.back().r() - gt.back().r()).norm();
  d.end_drift_percent = d.path_length_m > 0 ? 100.0 * d.end_error_m / d.path_length_m : 0.0;
  d.ate_rmse_m = std::sqrt(sq / static_cast<double>(gt.size()));
  return d;
}

DriftStats aligned_drift(const std::vector<Transform>& est, const std::vector<Transform>& gt) {
  if (est.size() != gt.size() || est.empty()) {
    throw std::runtime_error("aligned_drift: the trajectories differ in length (" +
                             std::to_string(est.size()) + " and " + std::to_string(gt.size()) +
                             " poses)");
  }
  // Horn (1987), in the SVD form of Umeyama (1991) without scale: C = U diag(1, 1, det(U V^T))
  // V^T from the cross-covariance sum (p_gt - mean_gt)(p_est - mean_est)^T, then the translation
  // that maps the estimate's centroid onto the truth's.
  const double n = static_cast<double>(gt.size());
  Eigen::Vector3d mean_est = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_gt = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < gt.size(); ++i) {
    mean_est += est[i].r() / n;
    mean_gt += gt[i].r() / n;
  }
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < gt.size(); ++i) {
    cross += (gt[i].r() - mean_gt) * (est[i].r() - mean_est).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d C_gt_est = svd.matrixU() * S * svd.matrixV().transpose();
  const Eigen::Vector3d r_est_gt_in_gt = mean_gt - C_gt_est * mean_est;
  std::vector<Transform> aligned;
  aligned.reserve(est.size());
  for (const Transform& T : est) {
    aligned.emplace_back(C_gt_est * T.C(), C_gt_est * T.r() + r_est_gt_in_gt);
  }
  return drift(aligned, gt);
}

std::vector<std::pair<int64_t, Transform>> read_euroc_ground_truth(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  std::vector<std::pair<int64_t, Transform>> rows;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.empty() || line[0] == '#' || line == "\r") {
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    long long t = 0;
    double v[7];
    if (!(s >> t >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6]) ||
        !std::all_of(v, v + 7, [](double x) { return std::isfinite(x); })) {
      throw std::runtime_error(path + ":" + std::to_string(line_number) +
                               ": expected 'timestamp_ns, px, py, pz, qw, qx, qy, qz, ...'");
    }
    if (!rows.empty() && t <= rows.back().first) {
      throw std::runtime_error(path + ":" + std::to_string(line_number) +
                               ": timestamps must increase");
    }
    Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw std::runtime_error(path + ":" + std::to_string(line_number) +
                               ": the quaternion is not of unit length");
    }
    rows.emplace_back(t, Transform(q.normalized(), Eigen::Vector3d(v[0], v[1], v[2])));
  }
  if (rows.empty()) {
    throw std::runtime_error(path + ": no ground-truth rows");
  }
  return rows;
}

std::optional<Transform> ground_truth_at(const std::vector<std::pair<int64_t, Transform>>& rows,
                                         int64_t t_ns, int64_t tolerance_ns) {
  const auto after = std::lower_bound(rows.begin(), rows.end(), t_ns,
                                      [](const auto& row, int64_t t) { return row.first < t; });
  auto best = rows.end();
  if (after != rows.end()) {
    best = after;
  }
  if (after != rows.begin() &&
      (best == rows.end() || t_ns - std::prev(after)->first < best->first - t_ns)) {
    best = std::prev(after);
  }
  if (best == rows.end() || std::llabs(best->first - t_ns) > tolerance_ns) {
    return std::nullopt;
  }
  return best->second;
}

std::vector<Transform> euroc_camera_truth(const std::vector<std::pair<int64_t, Transform>>& rows,
                                          const std::vector<double>& times_s,
                                          const Transform& T_body_camera, int64_t tolerance_ns) {
  std::vector<Transform> T_first_camera;
  for (const double t_s : times_s) {
    const int64_t t_ns = std::llround(t_s * 1e9);
    const auto T_world_body = ground_truth_at(rows, t_ns, tolerance_ns);
    if (!T_world_body) {
      throw std::runtime_error("no ground truth within " + std::to_string(tolerance_ns / 1000) +
                               " us of the frame at " + std::to_string(t_ns) + " ns");
    }
    T_first_camera.push_back(*T_world_body * T_body_camera);
  }
  if (!T_first_camera.empty()) {
    const Transform T_first_world = T_first_camera.front().inverse();
    for (auto& T : T_first_camera) {
      T = T_first_world * T;
    }
  }
  return T_first_camera;
}

}  // namespace homeward::perception
