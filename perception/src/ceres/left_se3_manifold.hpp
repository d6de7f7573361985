#pragma once
// A pose as a Ceres parameter block x = [q_x q_y q_z q_w, r_x r_y r_z] (Eigen's quaternion
// order; T = [C(q), r], p_a = C p_b + r), updated on the left as homeward's estimators are
// (se3.hpp): Plus(x, delta) = exp(delta^) T(x), Minus(y, x) = log(T(y) T(x)^-1). Ceres's own
// quaternion manifolds would do for the minimum, but their tangent (half the rotation angle for
// QuaternionManifold, the translation added in the parent frame) is not homeward's, and the
// covariances would not be comparable without a change of coordinates.

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "homeward/common/se3.hpp"
#include "homeward/common/so3.hpp"

namespace homeward::perception::ceres_reference {

constexpr int kPoseAmbient = 7;

inline Transform pose_from_block(const double* x) {
  return Transform(Eigen::Quaterniond(x[3], x[0], x[1], x[2]), Eigen::Vector3d(x[4], x[5], x[6]));
}

inline void pose_to_block(const Transform& T, double* x) {
  const Eigen::Quaterniond q = T.quaternion();
  x[0] = q.x();
  x[1] = q.y();
  x[2] = q.z();
  x[3] = q.w();
  x[4] = T.r().x();
  x[5] = T.r().y();
  x[6] = T.r().z();
}

class LeftSe3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseAmbient; }
  int TangentSize() const override { return 6; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    pose_to_block(Transform::exp(Eigen::Map<const Vector6d>(delta)) * pose_from_block(x),
                  x_plus_delta);
    return true;
  }

  // d Plus(x, delta) / d delta at delta = 0: exp(delta^) T = [exp(phi^) C, exp(phi^) r + J rho]
  // gives dr = rho + phi x r = rho - r^ phi, and q' = [phi / 2; 1] (x) q gives
  // d q_vec = 1/2 (q_w I - q_vec^) phi, d q_w = -1/2 q_vec . phi (the Hamilton product).
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    const Eigen::Vector3d q_vec(x[0], x[1], x[2]);
    const double q_w = x[3];
    const Eigen::Vector3d r(x[4], x[5], x[6]);
    J.block<3, 3>(0, 3) = 0.5 * (q_w * Eigen::Matrix3d::Identity() - so3::hat(q_vec));
    J.block<1, 3>(3, 3) = -0.5 * q_vec.transpose();
    J.block<3, 3>(4, 0).setIdentity();
    J.block<3, 3>(4, 3) = -so3::hat(r);
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::Map<Vector6d> xi(y_minus_x);
    xi = (pose_from_block(y) * pose_from_block(x).inverse()).log();
    return true;
  }

  // d Minus(y, x) / d y at y = x: the left inverse of PlusJacobian, (P^T P)^-1 P^T, so that
  // MinusJacobian(x) PlusJacobian(x) = I as Ceres requires.
  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    PlusJacobian(x, P.data());
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> M(jacobian);
    M = (P.transpose() * P).inverse() * P.transpose();
    return true;
  }
};

}  // namespace homeward::perception::ceres_reference
