#include "homeward/common/se3.hpp"

#include <cmath>

#include "homeward/common/so3.hpp"

namespace homeward {

Transform::Transform() : C_(Eigen::Matrix3d::Identity()), r_(Eigen::Vector3d::Zero()) {}

Transform::Transform(const Eigen::Matrix3d& C_a_b, const Eigen::Vector3d& r_b_a_in_a)
    : C_(C_a_b), r_(r_b_a_in_a) {}

Transform::Transform(const Eigen::Quaterniond& q_a_b, const Eigen::Vector3d& r_b_a_in_a)
    : C_(q_a_b.normalized().toRotationMatrix()), r_(r_b_a_in_a) {}

Transform::Transform(const Eigen::Matrix4d& T_a_b)
    : C_(so3::project(T_a_b.topLeftCorner<3, 3>())), r_(T_a_b.topRightCorner<3, 1>()) {}

Transform Transform::exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  return Transform(so3::exp(phi), so3::left_jacobian(phi) * rho);
}

Vector6d Transform::log() const {
  const Eigen::Vector3d phi = so3::log(C_);
  Vector6d xi;
  xi.head<3>() = so3::left_jacobian_inverse(phi) * r_;
  xi.tail<3>() = phi;
  return xi;
}

Eigen::Quaterniond Transform::quaternion() const { return Eigen::Quaterniond(C_).normalized(); }

Eigen::Matrix4d Transform::matrix() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = C_;
  T.topRightCorner<3, 1>() = r_;
  return T;
}

Transform Transform::inverse() const {
  const Eigen::Matrix3d C_t = C_.transpose();
  return Transform(C_t, -C_t * r_);
}

Transform Transform::operator*(const Transform& T_b_c) const {
  return Transform(C_ * T_b_c.C_, C_ * T_b_c.r_ + r_);
}

Eigen::Vector3d Transform::operator*(const Eigen::Vector3d& p_b) const { return C_ * p_b + r_; }

Matrix6d Transform::adjoint() const {
  Matrix6d ad = Matrix6d::Zero();
  ad.topLeftCorner<3, 3>() = C_;
  ad.topRightCorner<3, 3>() = so3::hat(r_) * C_;
  ad.bottomRightCorner<3, 3>() = C_;
  return ad;
}

Transform Transform::interpolate(const Transform& T_0, const Transform& T_1, double alpha) {
  const Vector6d xi = (T_1 * T_0.inverse()).log();
  return Transform::exp(alpha * xi) * T_0;
}

double Transform::rotation_angle() const { return so3::log(C_).norm(); }

namespace se3 {

Eigen::Matrix4d hat(const Vector6d& xi) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<3, 3>() = so3::hat(xi.tail<3>());
  m.topRightCorner<3, 1>() = xi.head<3>();
  return m;
}

Vector6d vee(const Eigen::Matrix4d& m) {
  Vector6d xi;
  xi.head<3>() = m.topRightCorner<3, 1>();
  xi.tail<3>() = so3::vee(m.topLeftCorner<3, 3>());
  return xi;
}

Matrix6d curly_hat(const Vector6d& xi) {
  Matrix6d m = Matrix6d::Zero();
  const Eigen::Matrix3d phi_hat = so3::hat(xi.tail<3>());
  m.topLeftCorner<3, 3>() = phi_hat;
  m.topRightCorner<3, 3>() = so3::hat(xi.head<3>());
  m.bottomRightCorner<3, 3>() = phi_hat;
  return m;
}

Eigen::Matrix3d q_matrix(const Vector6d& xi) {
  // Barfoot eq. 7.86b. The coefficients cancel catastrophically for small angles, where their
  // series are used instead (switch-over chosen where both agree to about 1e-12).
  const Eigen::Matrix3d rx = so3::hat(xi.head<3>());
  const Eigen::Matrix3d px = so3::hat(xi.tail<3>());
  const double angle = xi.tail<3>().norm();
  const double a2 = angle * angle;
  double c1 = 0.0;  // (phi - sin phi) / phi^3
  double c2 = 0.0;  // (phi^2 + 2 cos phi - 2) / (2 phi^4)
  double c3 = 0.0;  // (2 phi - 3 sin phi + phi cos phi) / (2 phi^5)
  if (angle < 2e-2) {
    c1 = 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0;
    c2 = 1.0 / 24.0 - a2 / 720.0 + a2 * a2 / 40320.0;
    c3 = 1.0 / 120.0 - a2 / 2520.0 + a2 * a2 / 120960.0;
  } else {
    const double s = std::sin(angle);
    const double c = std::cos(angle);
    c1 = (angle - s) / (a2 * angle);
    c2 = (a2 + 2.0 * c - 2.0) / (2.0 * a2 * a2);
    c3 = (2.0 * angle - 3.0 * s + angle * c) / (2.0 * a2 * a2 * angle);
  }
  const Eigen::Matrix3d pr = px * rx;
  const Eigen::Matrix3d rp = rx * px;
  const Eigen::Matrix3d prp = px * rx * px;
  return 0.5 * rx + c1 * (pr + rp + prp) + c2 * (px * pr + rp * px - 3.0 * prp) +
         c3 * (prp * px + px * prp);
}

Matrix6d left_jacobian(const Vector6d& xi) {
  Matrix6d J = Matrix6d::Zero();
  const Eigen::Matrix3d Jr = so3::left_jacobian(xi.tail<3>());
  J.topLeftCorner<3, 3>() = Jr;
  J.topRightCorner<3, 3>() = q_matrix(xi);
  J.bottomRightCorner<3, 3>() = Jr;
  return J;
}

Matrix6d left_jacobian_inverse(const Vector6d& xi) {
  Matrix6d J = Matrix6d::Zero();
  const Eigen::Matrix3d Ji = so3::left_jacobian_inverse(xi.tail<3>());
  J.topLeftCorner<3, 3>() = Ji;
  J.topRightCorner<3, 3>() = -Ji * q_matrix(xi) * Ji;
  J.bottomRightCorner<3, 3>() = Ji;
  return J;
}

Eigen::Matrix<double, 3, 6> point_jacobian(const Eigen::Vector3d& p_a) {
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>().setIdentity();
  J.rightCols<3>() = -so3::hat(p_a);
  return J;
}

}  // namespace se3
}  // namespace homeward
