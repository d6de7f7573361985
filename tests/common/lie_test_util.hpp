#pragma once
// Random draws for the Lie-group property tests: fixed seeds, so a failure reproduces.

#include <random>

#include <Eigen/Core>

#include "homeward/common/se3.hpp"

namespace homeward::test {

/// A rotation vector with a random axis and an angle drawn uniformly in [min_angle, max_angle].
inline Eigen::Vector3d random_rotation_vector(std::mt19937& rng, double min_angle,
                                              double max_angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(min_angle, max_angle);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng));
  return u(rng) * axis.normalized();
}

inline Vector6d random_twist(std::mt19937& rng, double max_angle, double max_translation) {
  std::uniform_real_distribution<double> u(-max_translation, max_translation);
  Vector6d xi;
  xi.head<3>() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  xi.tail<3>() = random_rotation_vector(rng, 0.0, max_angle);
  return xi;
}

inline Transform random_transform(std::mt19937& rng) {
  return Transform::exp(random_twist(rng, 3.1, 20.0));
}

}  // namespace homeward::test
