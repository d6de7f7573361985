#include "homeward/perception/pose_refiner.hpp"

#include <cmath>

#include <Eigen/Dense>

#include "homeward/common/so3.hpp"
#include "homeward/perception/ceres_reference.hpp"
#include "homeward/perception/stereo_reprojection.hpp"

namespace homeward::perception {

void RefineConfig::read(const ConfigNode& n) {
  n.read("solver", solver);
  n.read("cauchy_scale", cauchy_scale);
  n.read("max_iterations", max_iterations);
  n.read("function_tolerance", function_tolerance);
  n.read("inlier_threshold", inlier_threshold);
}

void RefineConfig::validate(const ConfigNode& n) const {
  n.require(solver == "analytic" || solver == "ceres", "solver", "must be analytic or ceres");
  n.require(solver != "ceres" || ceres_available(), "solver",
            "ceres: this build has no Ceres (install libceres-dev and rebuild)");
  n.require(cauchy_scale > 0.0, "cauchy_scale", "must be > 0");
  n.require(max_iterations >= 1, "max_iterations", "must be at least 1");
  n.require(function_tolerance > 0.0 && function_tolerance < 1.0, "function_tolerance",
            "must be in (0, 1)");
  n.require(inlier_threshold > 0.0, "inlier_threshold", "must be > 0");
}

namespace {

// One observation's whitened residual r = (predicted - measured) / sigma in (u, v, u_right) and
// its Jacobian with respect to a left perturbation xi = [rho; phi] of T_cur_ref: for
// p = T_cur_ref p_ref, dp/dxi = [I, -p^] (Barfoot, eq. 7.86), chained with the stereo pinhole's
// d r / d p (stereo_reprojection.hpp, the measurement model the bundle adjustment shares).
// Returns false when the point is behind the camera.
bool residual(const Transform& T, const StereoObservation& o, const StereoCamera& c,
              Eigen::Vector3d& r, Eigen::Matrix<double, 3, 6>& J) {
  const Eigen::Vector3d p = T * o.p_ref;
  if (p.z() <= 1e-3) {
    return false;
  }
  const StereoMeasurement m{o.u, o.v, o.u_right, o.sigma_px, o.has_right};
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> dr_dp;
  stereo_reprojection(p.data(), m, c, r.data(), dr_dp.data());
  Eigen::Matrix<double, 3, 6> dp_dxi;
  dp_dxi.leftCols<3>().setIdentity();
  dp_dxi.rightCols<3>() = -so3::hat(p);
  J = dr_dp * dp_dxi;
  return true;
}

// The robust cost 1/2 sum rho(|r|^2) with the Cauchy loss rho(s) = c^2 log(1 + s / c^2) (as
// Ceres's CauchyLoss), the normal equations of its iteratively reweighted Gauss-Newton step
// (weight rho'(s) = 1 / (1 + s / c^2)), and the inlier count.
struct NormalEquations {
  Matrix6d H = Matrix6d::Zero();
  Vector6d g = Vector6d::Zero();
  double cost = 0.0;
};

NormalEquations linearise(const Transform& T, const std::vector<StereoObservation>& obs,
                          const StereoCamera& cal, double c2) {
  NormalEquations n;
  Eigen::Vector3d r;
  Eigen::Matrix<double, 3, 6> J;
  for (const auto& o : obs) {
    if (!residual(T, o, cal, r, J)) {
      n.cost += 0.5 * c2 * std::log1p(3e6 / c2);  // as a residual of 1e3 per coordinate
      continue;
    }
    const double s = r.squaredNorm();
    const double weight = 1.0 / (1.0 + s / c2);
    n.cost += 0.5 * c2 * std::log1p(s / c2);
    n.H.noalias() += weight * J.transpose() * J;
    n.g.noalias() += weight * J.transpose() * r;
  }
  return n;
}

double robust_cost(const Transform& T, const std::vector<StereoObservation>& obs,
                   const StereoCamera& cal, double c2) {
  double cost = 0.0;
  Eigen::Vector3d r;
  Eigen::Matrix<double, 3, 6> J;
  for (const auto& o : obs) {
    const double s = residual(T, o, cal, r, J) ? r.squaredNorm() : 3e6;
    cost += 0.5 * c2 * std::log1p(s / c2);
  }
  return cost;
}

}  // namespace

double reprojection_error(const Transform& T, const StereoObservation& o, const StereoCamera& c) {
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
                         const StereoCamera& cal, const RefineConfig& cfg, bool want_covariance) {
  if (cfg.solver == "ceres") {
    return refine_pose_ceres(initial, obs, cal, cfg, want_covariance);
  }
  return refine_pose_analytic(initial, obs, cal, cfg, want_covariance);
}

RefineResult refine_pose_analytic(const Transform& initial,
                                  const std::vector<StereoObservation>& obs,
                                  const StereoCamera& cal, const RefineConfig& cfg,
                                  bool want_covariance) {
  RefineResult out;
  if (obs.size() < 3) {
    return out;
  }
  // Levenberg-Marquardt on SE(3) with the left update T <- exp(delta^) T: a 6x6 system per
  // iteration, which a general solver's per-problem set-up would cost many times over.
  const double c2 = cfg.cauchy_scale * cfg.cauchy_scale;
  Transform T = initial;
  NormalEquations n = linearise(T, obs, cal, c2);
  double lambda = 1e-4;
  for (int it = 0; it < cfg.max_iterations; ++it) {
    Matrix6d A = n.H;
    A.diagonal() *= 1.0 + lambda;
    A.diagonal().array() += 1e-9;
    const Vector6d delta = A.ldlt().solve(-n.g);
    if (!delta.allFinite()) {
      break;
    }
    const Transform candidate = Transform::exp(delta) * T;
    const double cost = robust_cost(candidate, obs, cal, c2);
    if (cost < n.cost) {
      T = candidate;
      const double decrease = (n.cost - cost) / std::max(n.cost, 1e-12);
      n = linearise(T, obs, cal, c2);
      lambda = std::max(lambda / 10.0, 1e-7);
      if (decrease < cfg.function_tolerance || delta.norm() < 1e-10) {
        break;  // converged, as Ceres's function tolerance
      }
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) {
        break;
      }
    }
  }
  out.T_cur_ref = T;
  out.final_cost = n.cost;
  for (const auto& o : obs) {
    if (reprojection_error(T, o, cal) <= cfg.inlier_threshold) {
      ++out.inliers;
    }
  }
  out.ok = true;
  if (want_covariance) {
    // The inverse of the reweighted Gauss-Newton Hessian at the solution, already in the left
    // perturbation xi = [rho; phi] and whitened units (the residuals carry 1 / sigma).
    Eigen::FullPivLU<Matrix6d> lu(n.H);
    out.covariance = lu.isInvertible() ? Matrix6d(lu.inverse()) : Matrix6d::Identity();
  }
  return out;
}

}  // namespace homeward::perception
