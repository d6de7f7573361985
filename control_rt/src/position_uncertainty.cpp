#include "homeward/control_rt/position_uncertainty.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "homeward/common/so3.hpp"
#include "homeward/ipc/pose_msg.hpp"

namespace homeward::control {

double position_sigma_m(const ipc::LocalizationSnapshot& s) {
  Matrix6d sigma;
  for (int i = 0; i < 36; ++i) {
    sigma(i / 6, i % 6) = s.covariance[i];
  }
  const Transform T_leaf_trunk = ipc::from_msg(s.T_leaf_trunk);
  const Eigen::Vector3d r = ipc::from_msg(s.T_sensor_vehicle_leaf).r();  // vehicle in leaf camera
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>() = Eigen::Matrix3d::Identity();
  J.rightCols<3>() = -so3::hat(r);
  J = -T_leaf_trunk.C().transpose() * J;
  const Eigen::Matrix3d cov_p = J * sigma * J.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov_p, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
}

}  // namespace homeward::control
