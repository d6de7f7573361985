#include "homeward/perception/pose_refiner.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "homeward/common/so3.hpp"

namespace homeward::perception {

void RefineConfig::read(const ConfigNode& n) {
  n.read("cauchy_scale", cauchy_scale);
  n.read("max_iterations", max_iterations);
  n.read("inlier_threshold", inlier_threshold);
}

void RefineConfig::validate(const ConfigNode& n) const {
  n.require(cauchy_scale > 0.0, "cauchy_scale", "must be > 0");
  n.require(max_iterations >= 1, "max_iterations", "must be at least 1");
  n.require(inlier_threshold > 0.0, "inlier_threshold", "must be > 0");
}

namespace {

struct StereoReprojection {
  StereoReprojection(const StereoObservation& o, const ipc::StereoCalibration& c)
      : obs(o), cal(c) {}

  template <class T>
  bool operator()(const T* q, const T* t, T* r) const {
    // q: Eigen quaternion (x, y, z, w) of C_cur_ref; t: r_ref_cur_in_cur.
    const Eigen::Quaternion<T> quat(q[3], q[0], q[1], q[2]);
    const Eigen::Matrix<T, 3, 1> p =
        quat * obs.p_ref.cast<T>() + Eigen::Matrix<T, 3, 1>(t[0], t[1], t[2]);
    if (p.z() <= T(1e-3)) {
      r[0] = r[1] = r[2] = T(1e3);
      return true;
    }
    const T inv_z = T(1.0) / p.z();
    const T u = T(cal.fx) * p.x() * inv_z + T(cal.cx);
    const T v = T(cal.fy) * p.y() * inv_z + T(cal.cy);
    const T ur = T(cal.fx) * (p.x() - T(cal.baseline_m)) * inv_z + T(cal.cx);
    const T w = T(1.0 / obs.sigma_px);
    r[0] = (u - T(obs.u)) * w;
    r[1] = (v - T(obs.v)) * w;
    r[2] = obs.has_right ? (ur - T(obs.u_right)) * w : T(0.0);
    return true;
  }

  StereoObservation obs;
  ipc::StereoCalibration cal;
};

}  // namespace

double reprojection_error(const Transform& T, const StereoObservation& o,
                          const ipc::StereoCalibration& c) {
  const Eigen::Vector3d p = T * o.p_ref;
  if (p.z() <= 1e-3) {
    return 1e9;
  }
  const double u = c.fx * p.x() / p.z() + c.cx;
  const double v = c.fy * p.y() / p.z() + c.cy;
  const double ur = c.fx * (p.x() - c.baseline_m) / p.z() + c.cx;
  const double du = u - o.u, dv = v - o.v, dr = o.has_right ? ur - o.u_right : 0.0;
  return std::sqrt((du * du + dv * dv + dr * dr) / (o.has_right ? 3.0 : 2.0)) / o.sigma_px;
}

RefineResult refine_pose(const Transform& initial, const std::vector<StereoObservation>& obs,
                         const ipc::StereoCalibration& cal, const RefineConfig& cfg,
                         bool want_covariance) {
  RefineResult out;
  if (obs.size() < 3) {
    return out;
  }
  const Eigen::Quaterniond q0 = initial.quaternion();
  double q[4] = {q0.x(), q0.y(), q0.z(), q0.w()};
  double t[3] = {initial.r().x(), initial.r().y(), initial.r().z()};
  ceres::Problem::Options popts;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popts);
  ceres::CauchyLoss loss(cfg.cauchy_scale);
  for (const auto& o : obs) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<StereoReprojection, 3, 4, 3>(
                                 new StereoReprojection(o, cal)),
                             &loss, q, t);
  }
  problem.SetManifold(q, new ceres::EigenQuaternionManifold());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = cfg.max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    return out;
  }
  out.T_cur_ref =
      Transform(Eigen::Quaterniond(q[3], q[0], q[1], q[2]), Eigen::Vector3d(t[0], t[1], t[2]));
  out.final_cost = summary.final_cost;
  for (const auto& o : obs) {
    if (reprojection_error(out.T_cur_ref, o, cal) <= cfg.inlier_threshold) {
      ++out.inliers;
    }
  }
  // Covariance in Ceres's tangent space: (delta_q, delta_t) with q <- exp(delta_q) q (left) and
  // t <- t + delta_t. homeward's left perturbation of T is xi = [rho; phi] with phi = delta_q
  // and rho = delta_t - phi x t, i.e. xi = M [delta_t; delta_q], M = [I, t^; 0, I].
  if (!want_covariance) {
    out.ok = true;
    return out;
  }
  ceres::Covariance::Options copts;
  copts.num_threads = 1;
  ceres::Covariance covariance(copts);
  std::vector<std::pair<const double*, const double*>> blocks = {{q, q}, {t, t}, {q, t}};
  if (covariance.Compute(blocks, &problem)) {
    double cqq[9], ctt[9], cqt[9];
    covariance.GetCovarianceBlockInTangentSpace(q, q, cqq);
    covariance.GetCovarianceBlockInTangentSpace(t, t, ctt);
    covariance.GetCovarianceBlockInTangentSpace(q, t, cqt);
    Matrix6d S;  // order [delta_t; delta_q]
    S.topLeftCorner<3, 3>() = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(ctt);
    S.bottomRightCorner<3, 3>() = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(cqq);
    const Eigen::Matrix3d Cqt = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(cqt);
    S.bottomLeftCorner<3, 3>() = Cqt;
    S.topRightCorner<3, 3>() = Cqt.transpose();
    Matrix6d M = Matrix6d::Identity();
    M.topRightCorner<3, 3>() = so3::hat(out.T_cur_ref.r());
    out.covariance = M * S * M.transpose();
  } else {
    out.covariance = Matrix6d::Identity();
  }
  out.ok = true;
  return out;
}

}  // namespace homeward::perception
