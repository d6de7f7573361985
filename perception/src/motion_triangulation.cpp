#include "homeward/perception/motion_triangulation.hpp"

#include <cmath>
#include <limits>

#include "homeward/perception/descriptor_matching.hpp"

namespace homeward::perception {
namespace {

Eigen::Vector3d ray(const StereoCamera& c, const Eigen::Vector2d& px) {
  return Eigen::Vector3d((px.x() - c.cx) / c.fx, (px.y() - c.cy) / c.fy, 1.0).normalized();
}

Eigen::Vector2d project(const StereoCamera& c, const Eigen::Vector3d& p) {
  return Eigen::Vector2d(c.fx * p.x() / p.z() + c.cx, c.fy * p.y() / p.z() + c.cy);
}

}  // namespace

bool triangulate_two_views(const StereoCamera& c, const Transform& T_np,
                           const Eigen::Vector2d& px_p, const Eigen::Vector2d& px_n,
                           const MotionTriangulationConfig& cfg, Eigen::Vector3d& p_new) {
  // Rays in the new frame: from the previous camera's centre, and from the origin.
  const Eigen::Vector3d o1 = T_np.r();
  const Eigen::Vector3d d1 = T_np.C() * ray(c, px_p);
  const Eigen::Vector3d d2 = ray(c, px_n);
  const double cos_angle = d1.dot(d2);
  if (cos_angle > std::cos(cfg.min_parallax_rad)) {
    return false;
  }
  // Closest points o1 + s d1 and t d2: minimise |o1 + s d1 - t d2|^2.
  const double b = d1.dot(d2);
  const double d = d1.dot(o1);
  const double e = d2.dot(o1);
  const double denom = 1.0 - b * b;
  if (denom < 1e-12) {
    return false;
  }
  const double s = (b * e - d) / denom;
  const double t = (e - b * d) / denom;
  if (s <= 0.0 || t <= 0.0) {
    return false;
  }
  p_new = 0.5 * ((o1 + s * d1) + t * d2);
  const Eigen::Vector3d p_prev = T_np.inverse() * p_new;
  return p_new.z() > 0.1 && p_prev.z() > 0.1 && p_new.z() < cfg.max_depth_m;
}

StereoLandmarks triangulate_from_motion(const MonoFeatures& previous, const MonoFeatures& current,
                                        const Transform& T_np, const StereoCamera& c,
                                        const MotionTriangulationConfig& cfg, int norm_type) {
  StereoLandmarks out;
  out.descriptors = cv::Mat(0, current.descriptors.cols, current.descriptors.type());
  if (previous.size() < 2 || current.size() < 2) {
    return out;
  }
  const auto pairs = match_descriptors(
      previous.descriptors, current.descriptors,
      MatchCriteria{norm_type, cfg.ratio, static_cast<double>(cfg.max_descriptor_distance)});
  std::vector<int> rows;
  const Transform T_pn = T_np.inverse();
  for (const auto& [i_prev, i_cur] : pairs) {
    const auto& a = previous.px[static_cast<std::size_t>(i_prev)];
    const auto& b = current.px[static_cast<std::size_t>(i_cur)];
    Eigen::Vector3d p;
    if (!triangulate_two_views(c, T_np, a, b, cfg, p)) {
      continue;
    }
    // Both views must see the point where the features are: this is the epipolar check.
    if ((project(c, p) - b).norm() > cfg.max_reprojection_px ||
        (project(c, T_pn * p) - a).norm() > cfg.max_reprojection_px) {
      continue;
    }
    // Covariance: central differences of the construction in the four pixel coordinates.
    Eigen::Matrix<double, 3, 4> J;
    const double h = 0.1;
    bool ok = true;
    for (int k = 0; k < 4 && ok; ++k) {
      Eigen::Vector2d a1 = a, a2 = a, b1 = b, b2 = b;
      if (k < 2) {
        a1[k] += h;
        a2[k] -= h;
      } else {
        b1[k - 2] += h;
        b2[k - 2] -= h;
      }
      Eigen::Vector3d p1, p2;
      ok = triangulate_two_views(c, T_np, a1, b1, cfg, p1) &&
           triangulate_two_views(c, T_np, a2, b2, cfg, p2);
      if (ok) {
        J.col(k) = (p1 - p2) / (2.0 * h);
      }
    }
    if (!ok) {
      continue;
    }
    const double sigma =
        cfg.pixel_sigma_px * std::pow(1.2, current.octave[static_cast<std::size_t>(i_cur)]);
    out.points.push_back(p);
    out.covariances.push_back(sigma * sigma * J * J.transpose());
    out.left_px.push_back(b);
    out.right_u.push_back(std::numeric_limits<double>::quiet_NaN());
    out.octave.push_back(current.octave[static_cast<std::size_t>(i_cur)]);
    out.from_motion.push_back(1);
    rows.push_back(i_cur);
  }
  out.descriptors =
      cv::Mat(static_cast<int>(rows.size()), current.descriptors.cols, current.descriptors.type());
  for (int k = 0; k < static_cast<int>(rows.size()); ++k) {
    current.descriptors.row(rows[static_cast<std::size_t>(k)]).copyTo(out.descriptors.row(k));
  }
  return out;
}

}  // namespace homeward::perception
