#pragma once
// SE(3), rigid transforms, in the notation of Barfoot, "State Estimation for Robotics" (2017),
// section 7.1, as used by lgmath and VT&R3.
//
// Naming: a Transform called T_a_b maps a point expressed in frame b into frame a,
//   p_a = T_a_b * p_b,   T_a_c = T_a_b * T_b_c.
// Its parts are C_a_b (rotation) and r_b_a_in_a (the origin of b expressed in a):
//   T_a_b = [C_a_b, r_b_a_in_a; 0, 1].
// Lie algebra vectors are xi = [rho; phi] (translation part first), T = exp(xi^), and
// perturbations are on the left: T = exp(delta^) T_bar.
//
// Perturbation Jacobians with left perturbations (Barfoot section 7.1.8 and 7.3):
//   compose, T_a_c = T_a_b T_b_c:  d_ac = d_ab + Ad(T_a_b) d_bc
//   inverse, T_b_a = T_a_b^-1:     d_ba = -Ad(T_b_a) d_ab
//   point,   p_a = T_a_b p_b:      dp_a/d_ab = [I, -p_a^]          (point_jacobian)
//   log,     xi = log(T):          dxi/d = J(xi)^-1                 (left_jacobian_inverse)

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace homeward {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

class Transform {
 public:
  /// The identity.
  Transform();
  /// From a rotation matrix (assumed orthonormal) and a translation.
  Transform(const Eigen::Matrix3d& C_a_b, const Eigen::Vector3d& r_b_a_in_a);
  /// From a unit quaternion (normalised here) and a translation.
  Transform(const Eigen::Quaterniond& q_a_b, const Eigen::Vector3d& r_b_a_in_a);
  /// From a homogeneous 4x4 matrix; the bottom row is ignored and the rotation re-projected.
  explicit Transform(const Eigen::Matrix4d& T_a_b);

  /// The exponential map (eq. 7.83): exp([rho; phi]^) = [C, J(phi) rho; 0, 1].
  static Transform exp(const Vector6d& xi);
  /// The logarithmic map, the inverse of exp, with |phi| in [0, pi].
  Vector6d log() const;

  const Eigen::Matrix3d& C() const { return C_; }
  const Eigen::Vector3d& r() const { return r_; }
  Eigen::Quaterniond quaternion() const;
  Eigen::Matrix4d matrix() const;

  Transform inverse() const;
  Transform operator*(const Transform& T_b_c) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_b) const;

  /// Ad(T) = [C, r^ C; 0, C] (eq. 7.45): T exp(xi^) T^-1 = exp((Ad(T) xi)^).
  Matrix6d adjoint() const;

  /// Geodesic interpolation, alpha = 0 gives T_0 and alpha = 1 gives T_1:
  /// T(alpha) = exp(alpha * log(T_1 T_0^-1)) T_0.
  static Transform interpolate(const Transform& T_0, const Transform& T_1, double alpha);

  /// Translation and rotation distance, for thresholds and tests.
  double translation_norm() const { return r_.norm(); }
  double rotation_angle() const;

 private:
  Eigen::Matrix3d C_;
  Eigen::Vector3d r_;
};

namespace se3 {

/// xi^ (eq. 7.75), a 4x4 matrix.
Eigen::Matrix4d hat(const Vector6d& xi);
/// The inverse of hat.
Vector6d vee(const Eigen::Matrix4d& xi_hat);
/// xi curly-hat (eq. 7.76), the adjoint of the Lie algebra: [phi^, rho^; 0, phi^].
Matrix6d curly_hat(const Vector6d& xi);
/// Left Jacobian of SE(3) (eq. 7.85): [J, Q; 0, J].
Matrix6d left_jacobian(const Vector6d& xi);
/// Its inverse (eq. 7.95): [J^-1, -J^-1 Q J^-1; 0, J^-1].
Matrix6d left_jacobian_inverse(const Vector6d& xi);
/// The Q block of the left Jacobian (eq. 7.86b).
Eigen::Matrix3d q_matrix(const Vector6d& xi);
/// d(T p)/d(delta) for a left perturbation of T, evaluated at p_a = T p: [I, -p_a^] (eq. 7.93).
Eigen::Matrix<double, 3, 6> point_jacobian(const Eigen::Vector3d& p_a);

}  // namespace se3
}  // namespace homeward
