#include "homeward/common/so3.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace homeward::so3 {
namespace {
// Below this angle the closed forms lose digits to cancellation; their Taylor series are used
// instead (truncation error is below 1e-18 there).
constexpr double kSmallAngle = 1e-3;
}  // namespace

Eigen::Matrix3d hat(const Eigen::Vector3d& phi) {
  Eigen::Matrix3d m;
  m << 0.0, -phi.z(), phi.y(), phi.z(), 0.0, -phi.x(), -phi.y(), phi.x(), 0.0;
  return m;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& m) {
  return 0.5 * Eigen::Vector3d(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

Eigen::Matrix3d exp(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  const Eigen::Matrix3d phi_hat = hat(phi);
  double a = 0.0;  // sin(angle) / angle
  double b = 0.0;  // (1 - cos(angle)) / angle^2
  if (angle < kSmallAngle) {
    const double a2 = angle * angle;
    a = 1.0 - a2 / 6.0 + a2 * a2 / 120.0;
    b = 0.5 - a2 / 24.0 + a2 * a2 / 720.0;
  } else {
    a = std::sin(angle) / angle;
    b = (1.0 - std::cos(angle)) / (angle * angle);
  }
  return Eigen::Matrix3d::Identity() + a * phi_hat + b * phi_hat * phi_hat;
}

Eigen::Vector3d log(const Eigen::Matrix3d& C) {
  // Through the quaternion (Shepperd's method inside Eigen) rather than acos of the trace, which
  // loses half the digits near 0 and the axis near pi.
  Eigen::Quaterniond q(C);
  q.normalize();
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();
  }
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) {
    return 2.0 * v;  // first order: angle = 2 asin(s) ~ 2 s
  }
  const double angle = 2.0 * std::atan2(s, q.w());
  return (angle / s) * v;
}

Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& phi) {
  // J = I + (1 - cos)/phi^2 phi^ + (phi - sin)/phi^3 phi^ phi^
  const double angle = phi.norm();
  const Eigen::Matrix3d phi_hat = hat(phi);
  double b = 0.0;
  double c = 0.0;
  if (angle < kSmallAngle) {
    const double a2 = angle * angle;
    b = 0.5 - a2 / 24.0 + a2 * a2 / 720.0;
    c = 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0;
  } else {
    b = (1.0 - std::cos(angle)) / (angle * angle);
    c = (angle - std::sin(angle)) / (angle * angle * angle);
  }
  return Eigen::Matrix3d::Identity() + b * phi_hat + c * phi_hat * phi_hat;
}

Eigen::Matrix3d left_jacobian_inverse(const Eigen::Vector3d& phi) {
  // J^-1 = I - 1/2 phi^ + (1 - (phi/2) cot(phi/2)) / phi^2 phi^ phi^
  const double angle = phi.norm();
  const Eigen::Matrix3d phi_hat = hat(phi);
  double d = 0.0;
  if (angle < kSmallAngle) {
    const double a2 = angle * angle;
    d = 1.0 / 12.0 + a2 / 720.0 + a2 * a2 / 30240.0;
  } else {
    const double half = 0.5 * angle;
    d = (1.0 - half * std::cos(half) / std::sin(half)) / (angle * angle);
  }
  return Eigen::Matrix3d::Identity() - 0.5 * phi_hat + d * phi_hat * phi_hat;
}

Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi) { return left_jacobian(-phi); }

Eigen::Matrix3d project(const Eigen::Matrix3d& C) {
  return Eigen::Quaterniond(C).normalized().toRotationMatrix();
}

}  // namespace homeward::so3
