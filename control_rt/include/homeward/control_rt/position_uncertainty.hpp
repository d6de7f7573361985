#pragma once
// How uncertain a snapshot says the vehicle's position on the route is: the standard deviation
// along the worst direction (the square root of the largest eigenvalue) of the vehicle origin's
// position covariance in the trunk frame, propagated from T_leaf_trunk's 6x6 covariance with the
// camera's lever arm. With T_leaf_trunk = exp(xi^) T_bar, xi = [rho; phi], and r the vehicle
// origin in the leaf camera's frame (T_sensor_vehicle_leaf's translation), the vehicle in the
// trunk is p = T_leaf_trunk^-1 r, and to first order
//   dp = -C_trunk_leaf (rho - r^ phi),   cov_p = J Sigma J^T,   J = -C_trunk_leaf [I, -r^]
// (Barfoot, State Estimation for Robotics, 7.3). The largest diagonal of Sigma's rho block, used
// before, ignored both the rotation's lever arm and the correlations. Pure, allocation-free.

#include "homeward/ipc/localization_snapshot.hpp"

namespace homeward::control {

double position_sigma_m(const ipc::LocalizationSnapshot& s);

}  // namespace homeward::control
