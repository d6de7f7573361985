#include "homeward/perception/bundle_adjustment.hpp"

#include <cmath>
#include <numeric>

#include <Eigen/Dense>

#include "homeward/common/so3.hpp"
#include "homeward/perception/ceres_reference.hpp"

namespace homeward::perception {

namespace {

using Matrix63 = Eigen::Matrix<double, 6, 3>;
using Matrix36 = Eigen::Matrix<double, 3, 6>;

// A point behind the camera costs as a residual of 1e3 per coordinate and pulls on nothing
// (stereo_reprojection.hpp's convention).
constexpr double kBehindSquaredNorm = 3e6;

struct ObservationJacobian {
  Eigen::Vector3d r;
  Matrix36 J_pose;          // d r / d delta, the left perturbation of T_k_0
  Eigen::Matrix3d J_point;  // d r / d p
};

// Whitened residual of one observation and, when J is not null, its Jacobians: for
// p_cam = T_k_0 p, d p_cam / d delta = [I, -p_cam^] (Barfoot eq. 7.86) and d p_cam / d p = C_k_0,
// chained with the stereo pinhole's d r / d p_cam. False when the point is behind the camera.
bool observe(const Transform& T_k_0, const Eigen::Vector3d& p, const StereoMeasurement& m,
             const StereoCamera& cal, Eigen::Vector3d& r, ObservationJacobian* J) {
  const Eigen::Vector3d p_cam = T_k_0 * p;
  if (p_cam.z() <= 1e-3) {
    return false;
  }
  if (J == nullptr) {
    stereo_reprojection(p_cam.data(), m, cal, r.data(), nullptr);
    return true;
  }
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> dr_dpc;
  stereo_reprojection(p_cam.data(), m, cal, r.data(), dr_dpc.data());
  J->r = r;
  J->J_pose.leftCols<3>() = dr_dpc;
  J->J_pose.rightCols<3>() = -dr_dpc * so3::hat(p_cam);
  J->J_point = dr_dpc * T_k_0.C();
  return true;
}

double cauchy(double squared_norm, double c2) { return 0.5 * c2 * std::log1p(squared_norm / c2); }

// The prior's whitened residual r = W e, e = log(T_b_0 T_a_0^-1 T_meas^-1), and its Jacobians:
// a left perturbation of T_b_0 moves e by J^-1(e) delta_b, one of T_a_0 by
// -J^-1(e) Ad(T_b_a) delta_a (Barfoot eqs. 7.95 and the inverse's Jacobian in se3.hpp).
struct PriorJacobian {
  Vector6d r;
  Matrix6d J_a, J_b;
};

PriorJacobian linearise_prior(const RelativePosePrior& prior, const std::vector<Transform>& T) {
  const Transform T_b_a =
      T[static_cast<std::size_t>(prior.b)] * T[static_cast<std::size_t>(prior.a)].inverse();
  const Vector6d e = (T_b_a * prior.T_b_a.inverse()).log();
  Vector6d w;
  w << Eigen::Vector3d::Constant(1.0 / prior.sigma_translation_m),
      Eigen::Vector3d::Constant(1.0 / prior.sigma_rotation_rad);
  PriorJacobian p;
  p.r = w.cwiseProduct(e);
  const Matrix6d Jinv = w.asDiagonal() * se3::left_jacobian_inverse(e);
  p.J_b = Jinv;
  p.J_a = -Jinv * T_b_a.adjoint();
  return p;
}

double prior_cost(const RelativePosePrior& prior, const std::vector<Transform>& T) {
  return 0.5 * linearise_prior(prior, T).r.squaredNorm();
}

double total_cost(const std::vector<Transform>& T, const std::vector<Eigen::Vector3d>& points,
                  const BundleProblem& problem, const StereoCamera& cal, double c2) {
  double cost = 0.0;
  Eigen::Vector3d r;
  for (const auto& o : problem.observations) {
    const bool ok =
        observe(T[static_cast<std::size_t>(o.pose)], points[static_cast<std::size_t>(o.point)],
                o.measurement, cal, r, nullptr);
    cost += cauchy(ok ? r.squaredNorm() : kBehindSquaredNorm, c2);
  }
  for (const auto& prior : problem.priors) {
    cost += prior_cost(prior, T);
  }
  return cost;
}

// The reweighted Gauss-Newton normal equations, split as [U W; W^T V]: U (all free poses,
// dense, the priors couple them) and g_c; one V block and g_p per landmark; one W block per
// observation of a free pose.
struct NormalEquations {
  Eigen::MatrixXd U;
  Eigen::VectorXd g_c;
  std::vector<Eigen::Matrix3d> V;
  std::vector<Eigen::Vector3d> g_p;
  std::vector<Matrix63> W;
  double cost = 0.0;
};

void linearise(const std::vector<Transform>& T, const std::vector<Eigen::Vector3d>& points,
               const BundleProblem& problem, const StereoCamera& cal, double c2,
               NormalEquations& n) {
  const auto P = static_cast<Eigen::Index>(T.size() - 1);
  n.U.setZero(6 * P, 6 * P);
  n.g_c.setZero(6 * P);
  n.V.assign(points.size(), Eigen::Matrix3d::Zero());
  n.g_p.assign(points.size(), Eigen::Vector3d::Zero());
  n.W.resize(problem.observations.size());
  n.cost = 0.0;
  ObservationJacobian J;
  Eigen::Vector3d r;
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    const auto& o = problem.observations[i];
    const auto j = static_cast<std::size_t>(o.point);
    if (!observe(T[static_cast<std::size_t>(o.pose)], points[j], o.measurement, cal, r, &J)) {
      n.cost += cauchy(kBehindSquaredNorm, c2);
      n.W[i].setZero();
      continue;
    }
    const double s = r.squaredNorm();
    const double weight = 1.0 / (1.0 + s / c2);
    n.cost += cauchy(s, c2);
    n.V[j].noalias() += weight * J.J_point.transpose() * J.J_point;
    n.g_p[j].noalias() += weight * J.J_point.transpose() * r;
    if (o.pose == 0) {
      n.W[i].setZero();
      continue;
    }
    const Eigen::Index c = 6 * (o.pose - 1);
    n.U.block<6, 6>(c, c).noalias() += weight * J.J_pose.transpose() * J.J_pose;
    n.g_c.segment<6>(c).noalias() += weight * J.J_pose.transpose() * r;
    n.W[i].noalias() = weight * J.J_pose.transpose() * J.J_point;
  }
  for (const auto& prior : problem.priors) {
    const PriorJacobian p = linearise_prior(prior, T);
    n.cost += 0.5 * p.r.squaredNorm();
    const int poses[2] = {prior.a, prior.b};
    const Matrix6d* Js[2] = {&p.J_a, &p.J_b};
    for (int x = 0; x < 2; ++x) {
      if (poses[x] == 0) {
        continue;
      }
      const Eigen::Index cx = 6 * (poses[x] - 1);
      n.g_c.segment<6>(cx).noalias() += Js[x]->transpose() * p.r;
      for (int y = 0; y < 2; ++y) {
        if (poses[y] != 0) {
          const Eigen::Index cy = 6 * (poses[y] - 1);
          n.U.block<6, 6>(cx, cy).noalias() += Js[x]->transpose() * *Js[y];
        }
      }
    }
  }
}

// Observation indices grouped by landmark (compressed rows), for the elimination.
struct ByPoint {
  std::vector<int> start;  // observations of point j: order[start[j] .. start[j + 1])
  std::vector<int> order;
};

ByPoint group_by_point(const BundleProblem& problem) {
  ByPoint g;
  g.start.assign(problem.points.size() + 1, 0);
  for (const auto& o : problem.observations) {
    ++g.start[static_cast<std::size_t>(o.point) + 1];
  }
  std::partial_sum(g.start.begin(), g.start.end(), g.start.begin());
  g.order.resize(problem.observations.size());
  std::vector<int> next(g.start.begin(), g.start.end() - 1);
  for (std::size_t i = 0; i < problem.observations.size(); ++i) {
    const auto j = static_cast<std::size_t>(problem.observations[i].point);
    g.order[static_cast<std::size_t>(next[j]++)] = static_cast<int>(i);
  }
  return g;
}

// The reduced camera system at damping lambda (Marquardt's scaling, diag *= 1 + lambda):
// S = U - W V^-1 W^T and b = -(g_c - W V^-1 g_p), with each landmark's damped V^-1 kept for the
// back-substitution.
struct ReducedSystem {
  Eigen::MatrixXd S;
  Eigen::VectorXd b;
  std::vector<Eigen::Matrix3d> V_inv;
};

void reduce_to_poses(const NormalEquations& n, const BundleProblem& problem,
                     const ByPoint& by_point, double lambda, ReducedSystem& r) {
  r.S = n.U;
  r.S.diagonal() *= 1.0 + lambda;
  r.S.diagonal().array() += 1e-9;
  r.b = -n.g_c;
  r.V_inv.resize(n.V.size());
  for (std::size_t j = 0; j < n.V.size(); ++j) {
    Eigen::Matrix3d V = n.V[j];
    V.diagonal() *= 1.0 + lambda;
    V.diagonal().array() += 1e-9;
    r.V_inv[j] = V.inverse();
    for (int a = by_point.start[j]; a < by_point.start[j + 1]; ++a) {
      const auto oa = static_cast<std::size_t>(by_point.order[static_cast<std::size_t>(a)]);
      const int pa = problem.observations[oa].pose;
      if (pa == 0) {
        continue;
      }
      const Matrix63 Y = n.W[oa] * r.V_inv[j];
      r.b.segment<6>(6 * (pa - 1)).noalias() += Y * n.g_p[j];
      for (int c = by_point.start[j]; c < by_point.start[j + 1]; ++c) {
        const auto oc = static_cast<std::size_t>(by_point.order[static_cast<std::size_t>(c)]);
        const int pc = problem.observations[oc].pose;
        if (pc != 0) {
          r.S.block<6, 6>(6 * (pa - 1), 6 * (pc - 1)).noalias() -= Y * n.W[oc].transpose();
        }
      }
    }
  }
}

// One damped step: the reduced camera system solved by Cholesky, then each landmark by
// back-substitution. False when the system is not positive definite at this damping.
bool solve_step(const NormalEquations& n, const BundleProblem& problem, const ByPoint& by_point,
                double lambda, Eigen::VectorXd& d_c, std::vector<Eigen::Vector3d>& d_p) {
  ReducedSystem r;
  reduce_to_poses(n, problem, by_point, lambda, r);
  const Eigen::LLT<Eigen::MatrixXd> llt(r.S);
  if (llt.info() != Eigen::Success) {
    return false;
  }
  d_c = llt.solve(r.b);
  d_p.resize(n.V.size());
  for (std::size_t j = 0; j < n.V.size(); ++j) {
    Eigen::Vector3d rhs = -n.g_p[j];
    for (int a = by_point.start[j]; a < by_point.start[j + 1]; ++a) {
      const auto oa = static_cast<std::size_t>(by_point.order[static_cast<std::size_t>(a)]);
      const int pa = problem.observations[oa].pose;
      if (pa != 0) {
        rhs.noalias() -= n.W[oa].transpose() * d_c.segment<6>(6 * (pa - 1));
      }
    }
    d_p[j] = r.V_inv[j] * rhs;
  }
  return d_c.allFinite();
}

}  // namespace

bool bundle_problem_well_formed(const BundleProblem& problem) {
  if (problem.T_k_0.size() < 2) {
    return false;
  }
  const auto poses = static_cast<int>(problem.T_k_0.size());
  const auto points = static_cast<int>(problem.points.size());
  for (const auto& o : problem.observations) {
    if (o.pose < 0 || o.pose >= poses || o.point < 0 || o.point >= points) {
      return false;
    }
  }
  for (const auto& p : problem.priors) {
    if (p.a < 0 || p.a >= poses || p.b < 0 || p.b >= poses || p.a == p.b) {
      return false;
    }
  }
  return true;
}

double bundle_cost(const BundleProblem& problem, const StereoCamera& calibration,
                   double cauchy_scale) {
  return total_cost(problem.T_k_0, problem.points, problem, calibration,
                    cauchy_scale * cauchy_scale);
}

Eigen::MatrixXd bundle_pose_covariance(const BundleProblem& problem,
                                       const StereoCamera& calibration, double cauchy_scale) {
  if (!bundle_problem_well_formed(problem)) {
    return {};
  }
  NormalEquations n;
  linearise(problem.T_k_0, problem.points, problem, calibration, cauchy_scale * cauchy_scale, n);
  ReducedSystem r;
  reduce_to_poses(n, problem, group_by_point(problem), 0.0, r);
  const Eigen::LLT<Eigen::MatrixXd> llt(r.S);
  if (llt.info() != Eigen::Success) {
    return {};
  }
  return llt.solve(Eigen::MatrixXd::Identity(r.S.rows(), r.S.cols()));
}

BundleSummary solve_bundle_adjustment(BundleProblem& problem, const StereoCamera& calibration,
                                      const BundleOptions& options) {
  if (options.solver == BundleSolver::kCeres) {
    return solve_bundle_adjustment_ceres(problem, calibration, options);
  }
  return solve_bundle_adjustment_schur(problem, calibration, options);
}

BundleSummary solve_bundle_adjustment_schur(BundleProblem& problem, const StereoCamera& calibration,
                                            const BundleOptions& options) {
  BundleSummary summary;
  if (!bundle_problem_well_formed(problem)) {
    return summary;
  }
  const double c2 = options.cauchy_scale * options.cauchy_scale;
  const ByPoint by_point = group_by_point(problem);
  NormalEquations n;
  linearise(problem.T_k_0, problem.points, problem, calibration, c2, n);
  summary.initial_cost = n.cost;
  double lambda = 1e-4;  // Ceres's default initial trust region radius, 1e4, inverted
  Eigen::VectorXd d_c;
  std::vector<Eigen::Vector3d> d_p;
  std::vector<Transform> T_candidate(problem.T_k_0.size());
  std::vector<Eigen::Vector3d> p_candidate(problem.points.size());
  for (summary.iterations = 0; summary.iterations < options.max_iterations;) {
    ++summary.iterations;
    if (!solve_step(n, problem, by_point, lambda, d_c, d_p)) {
      lambda *= 10.0;
      continue;
    }
    T_candidate[0] = problem.T_k_0[0];
    for (std::size_t k = 1; k < problem.T_k_0.size(); ++k) {
      T_candidate[k] =
          Transform::exp(d_c.segment<6>(6 * static_cast<Eigen::Index>(k - 1))) * problem.T_k_0[k];
    }
    for (std::size_t j = 0; j < problem.points.size(); ++j) {
      p_candidate[j] = problem.points[j] + d_p[j];
    }
    const double cost = total_cost(T_candidate, p_candidate, problem, calibration, c2);
    if (!(cost < n.cost)) {
      lambda *= 10.0;
      if (lambda > 1e8) {
        break;
      }
      continue;
    }
    const double decrease = (n.cost - cost) / std::max(n.cost, 1e-12);
    problem.T_k_0.swap(T_candidate);
    problem.points.swap(p_candidate);
    ++summary.accepted_steps;
    lambda = std::max(lambda / 10.0, 1e-9);
    linearise(problem.T_k_0, problem.points, problem, calibration, c2, n);
    if (decrease < options.function_tolerance) {
      break;
    }
  }
  summary.final_cost = n.cost;
  summary.usable = std::isfinite(n.cost);
  return summary;
}

}  // namespace homeward::perception
