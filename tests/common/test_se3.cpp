// Property tests of SE(3): exp/log, composition, inverse, the adjoint identities and every
// perturbation Jacobian the estimators use, checked against finite differences.

#include <gtest/gtest.h>

#include <cmath>

#include "homeward/common/se3.hpp"
#include "homeward/common/so3.hpp"
#include "lie_test_util.hpp"

namespace homeward {
namespace {

using test::random_transform;
using test::random_twist;

double distance(const Transform& a, const Transform& b) { return (a.matrix() - b.matrix()).norm(); }

TEST(Se3, LogOfExpIsTheIdentity) {
  std::mt19937 rng(11);
  for (double max_angle : {1e-8, 1e-2, 3.1}) {
    for (int i = 0; i < 200; ++i) {
      const Vector6d xi = random_twist(rng, max_angle, 10.0);
      EXPECT_LT((Transform::exp(xi).log() - xi).norm(), 1e-9) << xi.transpose();
    }
  }
}

TEST(Se3, ExpOfLogIsTheIdentity) {
  std::mt19937 rng(12);
  for (int i = 0; i < 200; ++i) {
    const Transform T = random_transform(rng);
    EXPECT_LT(distance(Transform::exp(T.log()), T), 1e-9);
  }
}

TEST(Se3, ExpMatchesTheMatrixExponentialSeries) {
  std::mt19937 rng(13);
  for (int i = 0; i < 20; ++i) {
    const Vector6d xi = random_twist(rng, 2.0, 3.0);
    const Eigen::Matrix4d A = se3::hat(xi);
    Eigen::Matrix4d sum = Eigen::Matrix4d::Identity();
    Eigen::Matrix4d term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * A / static_cast<double>(k);
      sum += term;
    }
    EXPECT_LT((Transform::exp(xi).matrix() - sum).norm(), 1e-10);
  }
}

TEST(Se3, NamesChainWhenComposing) {
  // T_a_c = T_a_b * T_b_c maps points of c into a, like applying T_b_c then T_a_b.
  std::mt19937 rng(14);
  for (int i = 0; i < 50; ++i) {
    const Transform T_a_b = random_transform(rng);
    const Transform T_b_c = random_transform(rng);
    const Eigen::Vector3d p_c(1.0, -2.0, 3.0);
    EXPECT_LT(((T_a_b * T_b_c) * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-9);
    EXPECT_LT(((T_a_b * T_b_c).matrix() - T_a_b.matrix() * T_b_c.matrix()).norm(), 1e-9);
  }
}

TEST(Se3, InverseUndoesTheTransform) {
  std::mt19937 rng(15);
  for (int i = 0; i < 50; ++i) {
    const Transform T = random_transform(rng);
    EXPECT_LT(distance(T * T.inverse(), Transform()), 1e-12);
    EXPECT_LT(distance(T.inverse() * T, Transform()), 1e-12);
  }
}

TEST(Se3, AdjointMovesTwistsThroughTransforms) {
  std::mt19937 rng(16);
  for (int i = 0; i < 100; ++i) {
    const Transform T = random_transform(rng);
    const Vector6d xi = random_twist(rng, 1.0, 2.0);
    // T exp(xi^) T^-1 = exp((Ad(T) xi)^)  (Barfoot eq. 7.46)
    EXPECT_LT(distance(T * Transform::exp(xi) * T.inverse(), Transform::exp(T.adjoint() * xi)),
              1e-9);
  }
}

TEST(Se3, AdjointIsAGroupHomomorphism) {
  std::mt19937 rng(17);
  for (int i = 0; i < 50; ++i) {
    const Transform A = random_transform(rng);
    const Transform B = random_transform(rng);
    EXPECT_LT(((A * B).adjoint() - A.adjoint() * B.adjoint()).norm(), 1e-9);
    EXPECT_LT((A.inverse().adjoint() - A.adjoint().inverse()).norm(), 1e-8);
  }
}

TEST(Se3, AdjointOfExpIsExpOfCurlyHat) {
  std::mt19937 rng(18);
  for (int i = 0; i < 20; ++i) {
    const Vector6d xi = random_twist(rng, 1.5, 2.0);
    const Matrix6d A = se3::curly_hat(xi);
    Matrix6d sum = Matrix6d::Identity();
    Matrix6d term = Matrix6d::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * A / static_cast<double>(k);
      sum += term;
    }
    EXPECT_LT((Transform::exp(xi).adjoint() - sum).norm(), 1e-9);
  }
}

// exp((xi + d)^) = exp((J(xi) d)^) exp(xi^) to first order.
TEST(Se3, LeftJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(19);
  const double eps = 1e-6;
  for (double max_angle : {1e-5, 1.9e-2, 0.5, 3.0}) {
    for (int i = 0; i < 30; ++i) {
      const Vector6d xi = random_twist(rng, max_angle, 5.0);
      const Transform T_inv = Transform::exp(xi).inverse();
      Matrix6d numeric;
      for (int k = 0; k < 6; ++k) {
        const Vector6d d = eps * Vector6d::Unit(k);
        numeric.col(k) =
            ((Transform::exp(xi + d) * T_inv).log() - (Transform::exp(xi - d) * T_inv).log()) /
            (2.0 * eps);
      }
      EXPECT_LT((numeric - se3::left_jacobian(xi)).norm(), 1e-6) << xi.transpose();
      EXPECT_LT(
          (se3::left_jacobian(xi) * se3::left_jacobian_inverse(xi) - Matrix6d::Identity()).norm(),
          1e-9);
    }
  }
}

TEST(Se3, QMatrixSeriesAndClosedFormAgreeAtTheSwitchOver) {
  Vector6d below;
  below << 1.0, -2.0, 0.5, Eigen::Vector3d(0.2, 0.3, -0.9).normalized() * (2e-2 - 1e-9);
  Vector6d above = below;
  above.tail<3>() = above.tail<3>().normalized() * (2e-2 + 1e-9);
  EXPECT_LT((se3::q_matrix(below) - se3::q_matrix(above)).norm(), 1e-8);
}

TEST(Se3, PointJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(20);
  const double eps = 1e-6;
  for (int i = 0; i < 50; ++i) {
    const Transform T = random_transform(rng);
    const Eigen::Vector3d p(3.0, -1.0, 7.0);
    Eigen::Matrix<double, 3, 6> numeric;
    for (int k = 0; k < 6; ++k) {
      const Vector6d d = eps * Vector6d::Unit(k);
      numeric.col(k) = ((Transform::exp(d) * T) * p - (Transform::exp(-d) * T) * p) / (2.0 * eps);
    }
    EXPECT_LT((numeric - se3::point_jacobian(T * p)).norm(), 1e-6);
  }
}

// Perturbing T_b_c on the left by d perturbs T_a_c = T_a_b T_b_c by Ad(T_a_b) d; perturbing
// T_a_b by d perturbs T_a_c by d; inverting negates and moves it by Ad(T^-1).
TEST(Se3, CompositionAndInversePerturbationsFollowTheAdjoint) {
  std::mt19937 rng(21);
  for (int i = 0; i < 50; ++i) {
    const Transform T_a_b = random_transform(rng);
    const Transform T_b_c = random_transform(rng);
    const Vector6d d = random_twist(rng, 1e-4, 1e-4);
    const Transform T_a_c = T_a_b * T_b_c;
    const Vector6d d_ac = (T_a_b * Transform::exp(d) * T_b_c * T_a_c.inverse()).log();
    EXPECT_LT((d_ac - T_a_b.adjoint() * d).norm(), 1e-7 * d.norm() + 1e-12);
    const Vector6d d_ac2 = (Transform::exp(d) * T_a_b * T_b_c * T_a_c.inverse()).log();
    EXPECT_LT((d_ac2 - d).norm(), 1e-9);
    const Vector6d d_inv = ((Transform::exp(d) * T_a_b).inverse() * T_a_b).log();
    EXPECT_LT((d_inv + T_a_b.inverse().adjoint() * d).norm(), 1e-7 * d.norm() + 1e-12);
  }
}

TEST(Se3, InterpolationIsGeodesic) {
  std::mt19937 rng(22);
  for (int i = 0; i < 50; ++i) {
    const Transform T_0 = random_transform(rng);
    const Transform T_1 = Transform::exp(random_twist(rng, 2.5, 5.0)) * T_0;
    EXPECT_LT(distance(Transform::interpolate(T_0, T_1, 0.0), T_0), 1e-9);
    EXPECT_LT(distance(Transform::interpolate(T_0, T_1, 1.0), T_1), 1e-9);
    // Two half steps make the whole step.
    const Transform half = Transform::interpolate(T_0, T_1, 0.5);
    const Transform step = half * T_0.inverse();
    EXPECT_LT(distance(step * step * T_0, T_1), 1e-8);
  }
}

TEST(Se3, MatrixAndQuaternionConstructorsAgree) {
  std::mt19937 rng(23);
  for (int i = 0; i < 20; ++i) {
    const Transform T = random_transform(rng);
    EXPECT_LT(distance(Transform(T.matrix()), T), 1e-12);
    EXPECT_LT(distance(Transform(T.quaternion(), T.r()), T), 1e-12);
  }
  // A slightly non-orthonormal matrix is projected back onto the group.
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M(0, 1) = 1e-6;
  const Transform T(M);
  EXPECT_LT((T.C() * T.C().transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

}  // namespace
}  // namespace homeward
