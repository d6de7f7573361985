#pragma once
// The localization chain of VT&R (Paton et al.; VT&R3's LocalizationChain): where the live view
// is relative to the learned (privileged) route, updated every frame.
//
//   trunk   the privileged vertex closest to the leaf (searched near the last trunk, both ways
//           along the route, so it works while the route is flown in reverse);
//   branch  the privileged vertex of the last successful localization;
//   twig    the live keyframe that was localized against the branch;
//   leaf    the latest frame.
//
//   T_leaf_trunk = T_leaf_twig * T_twig_branch * T_branch_trunk
//
// T_leaf_twig comes from VO at every frame (and carries over new live keyframes by composing
// their VO edges), T_twig_branch from localization, T_branch_trunk from the privileged chain of
// the pose graph. When localization fails the chain dead-reckons on VO, says it is not
// localized, and counts the consecutive failures. Pure logic: no threads, no clock.
//
// Uncertainty travels with the transforms as in VT&R3's TransformWithCovariance (left
// perturbations xi = [rho; phi], Barfoot's eq. 7.280 for a composition of independent poses):
//   Sigma(T_ab T_bc) = Sigma_ab + Ad(T_ab) Sigma_bc Ad(T_ab)^T.
// Sigma_twig_branch is the localization's; a new twig composes VO's keyframe edge onto it, so it
// grows while dead-reckoning until a localization replaces it; Sigma_leaf_twig is VO's of the
// frame against its keyframe. The privileged chain (branch to trunk) is the route's own frame,
// the reference the return is measured against, and adds none.

#include <cstdint>
#include <deque>
#include <optional>

#include "homeward/common/se3.hpp"
#include "homeward/perception/pose_graph.hpp"

namespace homeward::perception {

struct ChainConfig {
  int search_radius = 6;                   // privileged vertices either side of the last trunk
  double rotation_weight_m_per_rad = 2.0;  // trunk cost = |t| + w * angle
  int velocity_window = 8;                 // frames in the constant-velocity fit
};

class LocalizationChain {
 public:
  LocalizationChain(const PoseGraph& graph, const ChainConfig& config)
      : graph_(graph), config_(config) {}

  /// Starts the chain: the leaf is at T_leaf_vertex from a privileged vertex (a first
  /// localization, or the end of the learned route at the start of the return, where VO knows
  /// the leaf's pose but nothing has localized it yet: localized false).
  void initialise(uint64_t vertex, const Transform& T_leaf_vertex, const Matrix6d& covariance,
                  int64_t t_ns, bool localized = true);

  /// Every frame: the leaf relative to the current twig, from VO, with VO's covariance.
  void update_leaf(const Transform& T_leaf_twig, const Matrix6d& covariance, int64_t t_ns);
  /// A new live keyframe: the old twig's estimate moves on to it by the VO edge T_new_old
  /// (covariance: VO's of the edge), until a localization of the new keyframe replaces it.
  void new_twig(const Transform& T_new_twig_old_twig, const Matrix6d& covariance);
  /// A localization of the current twig against privileged vertex `branch`.
  void localized(uint64_t branch, const Transform& T_twig_branch, const Matrix6d& covariance);
  /// A failed localization of the current twig.
  void localization_failed() {
    ++consecutive_failures_;
    localized_ = false;
  }

  bool initialised() const { return initialised_; }
  bool localized() const { return localized_; }
  uint32_t consecutive_failures() const { return consecutive_failures_; }
  uint64_t trunk() const { return trunk_; }
  uint64_t branch() const { return branch_; }
  Transform T_leaf_trunk() const;
  Transform T_twig_branch() const { return T_twig_branch_; }
  /// Covariance of T_leaf_trunk.
  Matrix6d covariance() const;
  /// Leaf velocity in the trunk frame from a least-squares constant-velocity fit over the
  /// recent leaf positions.
  Eigen::Vector3d leaf_velocity_in_trunk() const;

 private:
  void search_trunk();

  const PoseGraph& graph_;
  ChainConfig config_;
  bool initialised_ = false;
  bool localized_ = false;
  uint32_t consecutive_failures_ = 0;
  uint64_t trunk_ = 0;
  uint64_t branch_ = 0;
  Transform T_leaf_twig_;
  Transform T_twig_branch_;
  Transform T_branch_trunk_;
  Matrix6d cov_leaf_twig_ = Matrix6d::Zero();
  Matrix6d cov_twig_branch_ = Matrix6d::Zero();
  // Leaf positions in the branch frame (fixed between localizations), for the velocity fit.
  std::deque<std::pair<int64_t, Eigen::Vector3d>> history_;
};

}  // namespace homeward::perception
