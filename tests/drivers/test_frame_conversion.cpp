// FLU/ENU <-> FRD/NED: the conversions must agree with what a pilot sees.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "homeward/drivers/autopilot/frame_conversion.hpp"

namespace homeward {
namespace {

using namespace drivers;

TEST(FrameConversion, NorthIsYInEnuAndXInNed) {
  const Eigen::Vector3d north_ned(1, 0, 0);
  EXPECT_TRUE(ned_to_enu(north_ned).isApprox(Eigen::Vector3d(0, 1, 0)));
  const Eigen::Vector3d down_ned(0, 0, 1);
  EXPECT_TRUE(ned_to_enu(down_ned).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(enu_to_ned(ned_to_enu(Eigen::Vector3d(1, 2, 3))).isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(FrameConversion, HeadingEastIsYawZeroInEnuAndNinetyDegreesInNed) {
  const Eigen::Matrix3d C = attitude_ned_frd_to_enu_flu(Euler{0.0, 0.0, M_PI / 2});
  const Euler e = euler_from_rotation(C);
  EXPECT_NEAR(e.yaw, 0.0, 1e-12);
  EXPECT_NEAR(e.roll, 0.0, 1e-12);
  EXPECT_NEAR(e.pitch, 0.0, 1e-12);
  // The nose (body x) points east.
  EXPECT_TRUE((C * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitX()));
}

TEST(FrameConversion, NoseUpIsPositivePitchInFrdAndNegativeInFlu) {
  const Eigen::Matrix3d C = attitude_ned_frd_to_enu_flu(Euler{0.0, 0.2, 0.0});
  EXPECT_GT((C * Eigen::Vector3d::UnitX()).z(), 0.0) << "nose up";
  EXPECT_NEAR(euler_from_rotation(C).pitch, -0.2, 1e-12);
}

TEST(FrameConversion, RightWingDownIsPositiveRollInBoth) {
  const Eigen::Matrix3d C = attitude_ned_frd_to_enu_flu(Euler{0.3, 0.0, 0.0});
  EXPECT_GT((C * Eigen::Vector3d::UnitY()).z(), 0.0) << "left wing up";
  EXPECT_NEAR(euler_from_rotation(C).roll, 0.3, 1e-12);
}

TEST(FrameConversion, RoundTripOverRandomAttitudes) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> a(-1.4, 1.4);
  for (int i = 0; i < 500; ++i) {
    const Euler ned{a(rng), a(rng), 2.0 * a(rng)};
    const Euler back = attitude_enu_flu_to_ned_frd(attitude_ned_frd_to_enu_flu(ned));
    EXPECT_NEAR(back.roll, ned.roll, 1e-9);
    EXPECT_NEAR(back.pitch, ned.pitch, 1e-9);
    EXPECT_NEAR(std::remainder(back.yaw - ned.yaw, 2 * M_PI), 0.0, 1e-9);
  }
}

TEST(FrameConversion, BodyRatesFlipYAndZ) {
  EXPECT_TRUE(frd_to_flu(Eigen::Vector3d(1, 2, 3)).isApprox(Eigen::Vector3d(1, -2, -3)));
  EXPECT_TRUE(flu_to_frd(frd_to_flu(Eigen::Vector3d(1, 2, 3))).isApprox(Eigen::Vector3d(1, 2, 3)));
}

}  // namespace
}  // namespace homeward
