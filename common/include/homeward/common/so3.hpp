#pragma once
// SO(3), the rotation group, in the notation of Barfoot, "State Estimation for Robotics" (2017),
// section 7.1: a rotation is C = exp(phi^) with phi = phi * a the rotation vector, and
// perturbations are applied on the left, C = exp(delta^) C_bar.

#include <Eigen/Core>

namespace homeward::so3 {

/// phi^ (Barfoot eq. 7.2): the skew-symmetric matrix with phi^ v = phi x v.
Eigen::Matrix3d hat(const Eigen::Vector3d& phi);

/// The inverse of hat. The input is assumed skew-symmetric; only its antisymmetric part is read.
Eigen::Vector3d vee(const Eigen::Matrix3d& phi_hat);

/// Rodrigues' formula (eq. 7.14).
Eigen::Matrix3d exp(const Eigen::Vector3d& phi);

/// The rotation vector of C, with |phi| in [0, pi]; accurate near 0 and near pi.
Eigen::Vector3d log(const Eigen::Matrix3d& C);

/// Left Jacobian J(phi) (eq. 7.37): exp((phi + d)^) ~ exp((J(phi) d)^) exp(phi^).
Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& phi);

/// Inverse of the left Jacobian (eq. 7.38).
Eigen::Matrix3d left_jacobian_inverse(const Eigen::Vector3d& phi);

/// Right Jacobian, J_r(phi) = J(-phi): exp((phi + d)^) ~ exp(phi^) exp((J_r(phi) d)^).
Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi);

/// Re-orthonormalises a rotation matrix that has drifted through repeated products.
Eigen::Matrix3d project(const Eigen::Matrix3d& C);

}  // namespace homeward::so3
