// Property tests of SO(3): the identities of Barfoot chapter 7 must hold for rotations drawn
// over the whole group, near the identity (where series take over) and near pi (where the
// logarithm's axis is hard to recover).

#include <gtest/gtest.h>

#include <cmath>

#include "homeward/common/so3.hpp"
#include "lie_test_util.hpp"

namespace homeward {
namespace {

using test::random_rotation_vector;

struct AngleRange {
  double min;
  double max;
};
const AngleRange kRanges[] = {{0.0, 1e-7}, {1e-6, 2e-3}, {1e-3, 3.0}, {3.1, M_PI - 1e-9}};

TEST(So3, HatIsTheCrossProductAndVeeInvertsIt) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d a = random_rotation_vector(rng, 0.0, 5.0);
    const Eigen::Vector3d b = random_rotation_vector(rng, 0.0, 5.0);
    EXPECT_LT((so3::hat(a) * b - a.cross(b)).norm(), 1e-12);
    EXPECT_LT((so3::vee(so3::hat(a)) - a).norm(), 1e-15);
  }
}

TEST(So3, ExpGivesARotationAndLogInvertsIt) {
  std::mt19937 rng(2);
  for (const auto& range : kRanges) {
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d phi = random_rotation_vector(rng, range.min, range.max);
      const Eigen::Matrix3d C = so3::exp(phi);
      EXPECT_LT((C * C.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(C.determinant(), 1.0, 1e-12);
      const Eigen::Vector3d back = so3::log(C);
      EXPECT_LT((back - phi).norm(), 1e-9 * std::max(1.0, phi.norm())) << "angle " << phi.norm();
      EXPECT_LT((so3::exp(back) - C).norm(), 1e-12);
    }
  }
}

TEST(So3, ExpMatchesEigenAngleAxis) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d phi = random_rotation_vector(rng, 0.0, 3.0);
    const Eigen::Matrix3d expected =
        Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((so3::exp(phi) - expected).norm(), 1e-12);
  }
}

TEST(So3, LogAtExactlyPiRecoversTheAxis) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const Eigen::Matrix3d C = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
  const Eigen::Vector3d phi = so3::log(C);
  EXPECT_NEAR(phi.norm(), M_PI, 1e-9);
  EXPECT_NEAR(std::abs(phi.normalized().dot(axis)), 1.0, 1e-9);
}

// exp((phi + d)^) = exp((J(phi) d)^) exp(phi^) to first order: check J column by column with
// central differences.
TEST(So3, LeftJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(4);
  const double eps = 1e-6;
  for (const auto& range : kRanges) {
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d phi = random_rotation_vector(rng, range.min, std::min(range.max, 3.0));
      const Eigen::Matrix3d C = so3::exp(phi);
      Eigen::Matrix3d numeric;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d d = eps * Eigen::Vector3d::Unit(k);
        const Eigen::Vector3d plus = so3::log(so3::exp(phi + d) * C.transpose());
        const Eigen::Vector3d minus = so3::log(so3::exp(phi - d) * C.transpose());
        numeric.col(k) = (plus - minus) / (2.0 * eps);
      }
      EXPECT_LT((numeric - so3::left_jacobian(phi)).norm(), 1e-7) << "angle " << phi.norm();
    }
  }
}

TEST(So3, RightJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  const double eps = 1e-6;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d phi = random_rotation_vector(rng, 0.0, 3.0);
    const Eigen::Matrix3d C = so3::exp(phi);
    Eigen::Matrix3d numeric;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = eps * Eigen::Vector3d::Unit(k);
      numeric.col(k) = (so3::log(C.transpose() * so3::exp(phi + d)) -
                        so3::log(C.transpose() * so3::exp(phi - d))) /
                       (2.0 * eps);
    }
    EXPECT_LT((numeric - so3::right_jacobian(phi)).norm(), 1e-7);
  }
}

TEST(So3, LeftJacobianInverseIsItsInverse) {
  std::mt19937 rng(6);
  for (const auto& range : kRanges) {
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d phi = random_rotation_vector(rng, range.min, std::min(range.max, 3.0));
      const Eigen::Matrix3d product = so3::left_jacobian(phi) * so3::left_jacobian_inverse(phi);
      EXPECT_LT((product - Eigen::Matrix3d::Identity()).norm(), 1e-10) << "angle " << phi.norm();
    }
  }
}

// J(phi) = C J(phi)^T: a classic identity (Barfoot eq. 7.40) tying the closed forms together.
TEST(So3, LeftAndRightJacobiansAreRelatedByTheRotation) {
  std::mt19937 rng(7);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d phi = random_rotation_vector(rng, 0.0, 3.0);
    EXPECT_LT((so3::left_jacobian(phi) - so3::exp(phi) * so3::right_jacobian(phi)).norm(), 1e-12);
  }
}

TEST(So3, SeriesAndClosedFormsAgreeAtTheSwitchOver) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.4, 0.8).normalized();
  const Eigen::Vector3d below = (1e-3 - 1e-9) * axis;
  const Eigen::Vector3d above = (1e-3 + 1e-9) * axis;
  EXPECT_LT((so3::exp(below) - so3::exp(above)).norm(), 1e-8);
  EXPECT_LT((so3::left_jacobian(below) - so3::left_jacobian(above)).norm(), 1e-8);
  EXPECT_LT((so3::left_jacobian_inverse(below) - so3::left_jacobian_inverse(above)).norm(), 1e-8);
}

}  // namespace
}  // namespace homeward
