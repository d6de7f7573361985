#include "homeward/perception/localization_chain.hpp"

#include <limits>

namespace homeward::perception {

namespace {

// Sigma(T_ab T_bc) for independent T_ab and T_bc, left perturbations.
Matrix6d compose(const Transform& T_ab, const Matrix6d& cov_ab, const Matrix6d& cov_bc) {
  const Matrix6d Ad = T_ab.adjoint();
  return cov_ab + Ad * cov_bc * Ad.transpose();
}

}  // namespace

void LocalizationChain::initialise(uint64_t vertex, const Transform& T_leaf_vertex,
                                   const Matrix6d& covariance, int64_t t_ns, bool localized) {
  cov_leaf_twig_ = Matrix6d::Zero();
  cov_twig_branch_ = covariance;
  initialised_ = true;
  localized_ = localized;
  consecutive_failures_ = 0;
  trunk_ = branch_ = vertex;
  T_leaf_twig_ = Transform();
  T_twig_branch_ = T_leaf_vertex;
  T_branch_trunk_ = Transform();
  history_.clear();
  history_.emplace_back(t_ns, T_leaf_vertex.inverse().r());
}

Transform LocalizationChain::T_leaf_trunk() const {
  return T_leaf_twig_ * T_twig_branch_ * T_branch_trunk_;
}

Matrix6d LocalizationChain::covariance() const {
  return compose(T_leaf_twig_, cov_leaf_twig_, cov_twig_branch_);
}

void LocalizationChain::update_leaf(const Transform& T_leaf_twig, const Matrix6d& covariance,
                                    int64_t t_ns) {
  T_leaf_twig_ = T_leaf_twig;
  cov_leaf_twig_ = covariance;
  const Transform T_branch_leaf = (T_leaf_twig_ * T_twig_branch_).inverse();
  history_.emplace_back(t_ns, T_branch_leaf.r());
  while (static_cast<int>(history_.size()) > config_.velocity_window) {
    history_.pop_front();
  }
  search_trunk();
}

void LocalizationChain::new_twig(const Transform& T_new_old, const Matrix6d& covariance) {
  // The leaf was at T_leaf_twig relative to the old twig; the new twig is the current frame.
  cov_twig_branch_ = compose(T_new_old, covariance, cov_twig_branch_);
  T_twig_branch_ = T_new_old * T_twig_branch_;
  T_leaf_twig_ = Transform();
  cov_leaf_twig_ = Matrix6d::Zero();
}

void LocalizationChain::localized(uint64_t branch, const Transform& T_twig_branch,
                                  const Matrix6d& covariance) {
  // Keep the velocity history continuous: re-express it in the new branch frame.
  const Transform T_old_branch_leaf = (T_leaf_twig_ * T_twig_branch_).inverse();
  const Transform T_new_branch_leaf = (T_leaf_twig_ * T_twig_branch).inverse();
  const Transform T_new_old = T_new_branch_leaf * T_old_branch_leaf.inverse();
  for (auto& [t, p] : history_) {
    p = T_new_old * p;
  }
  branch_ = branch;
  T_twig_branch_ = T_twig_branch;
  cov_twig_branch_ = covariance;
  localized_ = true;
  consecutive_failures_ = 0;
  const auto T = graph_.chain_transform(branch_, trunk_);
  if (T) {
    T_branch_trunk_ = *T;
  } else {
    trunk_ = branch_;
    T_branch_trunk_ = Transform();
  }
  search_trunk();
}

void LocalizationChain::search_trunk() {
  // The privileged vertex closest to the leaf, near the last trunk, in both directions.
  const Transform T_leaf_trunk = this->T_leaf_trunk();
  double best_cost = std::numeric_limits<double>::infinity();
  uint64_t best = trunk_;
  Transform best_T_branch = T_branch_trunk_;
  for (uint64_t candidate : graph_.window(trunk_, config_.search_radius, config_.search_radius)) {
    const auto T_trunk_candidate = graph_.chain_transform(trunk_, candidate);
    if (!T_trunk_candidate) {
      continue;
    }
    const Transform T_leaf_candidate = T_leaf_trunk * *T_trunk_candidate;
    const double cost = T_leaf_candidate.translation_norm() +
                        config_.rotation_weight_m_per_rad * T_leaf_candidate.rotation_angle();
    if (cost < best_cost) {
      best_cost = cost;
      best = candidate;
      best_T_branch = T_branch_trunk_ * *T_trunk_candidate;
    }
  }
  trunk_ = best;
  T_branch_trunk_ = best_T_branch;
}

Eigen::Vector3d LocalizationChain::leaf_velocity_in_trunk() const {
  if (history_.size() < 2) {
    return Eigen::Vector3d::Zero();
  }
  // Least squares p(t) = p0 + v t over the window, per axis.
  double mt = 0.0;
  Eigen::Vector3d mp = Eigen::Vector3d::Zero();
  for (const auto& [t, p] : history_) {
    mt += static_cast<double>(t - history_.front().first) * 1e-9;
    mp += p;
  }
  const double n = static_cast<double>(history_.size());
  mt /= n;
  mp /= n;
  double stt = 0.0;
  Eigen::Vector3d stp = Eigen::Vector3d::Zero();
  for (const auto& [t, p] : history_) {
    const double dt = static_cast<double>(t - history_.front().first) * 1e-9 - mt;
    stt += dt * dt;
    stp += dt * (p - mp);
  }
  if (stt < 1e-12) {
    return Eigen::Vector3d::Zero();
  }
  const Eigen::Vector3d v_branch = stp / stt;
  // Rotate into the trunk frame: C_trunk_branch.
  return T_branch_trunk_.inverse().C() * v_branch;
}

}  // namespace homeward::perception
