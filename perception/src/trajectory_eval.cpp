#include "homeward/perception/trajectory_eval.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

}  // namespace homeward::perception
