// PX4's airframe as the bench reads it: the parameter defaults of an airframe file, and the
// rotor geometry PX4's control allocation assumes, checked against what the allocator would
// command (roll right raises the left rotors, the CCW pair yaws the body clockwise). The
// shipped SITL's own none_iris file is read where ../shared/tools/px4-sitl is present.

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "homeward/hil/px4_airframe.hpp"
#include "homeward/hil/px4_sitl_config.hpp"

namespace homeward::hil {
namespace {

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name + "_" + std::to_string(getpid());
  std::ofstream(path) << text;
  return path;
}

TEST(Px4Airframe, ReadsTheSetDefaultLinesAndNamesALineWithoutANumber) {
  const std::string good = write_file("airframe_good",
                                      "#!/bin/sh\n# @name test\n. ${R}etc/init.d/rc.mc_defaults\n"
                                      "param set-default CA_ROTOR_COUNT 4\n"
                                      "param set-default CA_ROTOR0_PX -0.25\n"
                                      "param set CA_ROTOR0_PY 9\n");
  const Px4Params p = read_px4_airframe_defaults(good);
  EXPECT_EQ(p.size(), 2u) << "only set-default lines are defaults";
  EXPECT_DOUBLE_EQ(p.at("CA_ROTOR0_PX"), -0.25);
  const std::string bad =
      write_file("airframe_bad", "param set-default CA_ROTOR_COUNT 4\nparam set-default X four\n");
  try {
    read_px4_airframe_defaults(bad);
    FAIL() << "a non-number was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_px4_airframe_defaults(good + ".missing"), std::runtime_error);
  std::filesystem::remove(good);
  std::filesystem::remove(bad);
}

TEST(Px4Airframe, ARotorWithoutItsPositionOrAFrameThatIsNotAQuadIsRefused) {
  Px4Params p{{"CA_ROTOR_COUNT", 6.0}};
  EXPECT_THROW(px4_rotor_layout(p), std::invalid_argument);
  p["CA_ROTOR_COUNT"] = 4.0;
  try {
    px4_rotor_layout(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CA_ROTOR0_PX"), std::string::npos) << e.what();
  }
}

TEST(Px4Airframe, TheShippedIrisTurnsTheBodyTheWayPx4sAllocatorExpects) {
  const std::string binary = find_px4_sitl(Px4SitlConfig{});
  if (binary.empty()) {
    GTEST_SKIP() << "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place it at "
                    "../shared/tools/px4-sitl/bin/px4)";
  }
  const std::string file = px4_airframe_file(px4_romfs_of(binary), "none_iris");
  ASSERT_FALSE(file.empty()) << "no none_iris airframe in " << px4_romfs_of(binary);
  EXPECT_NE(file.find("10016_none_iris"), std::string::npos) << file;
  const RotorLayout rotors = px4_rotor_layout(read_px4_airframe_defaults(file));
  QuadFrame frame(QuadFrameConfig{}, 1.5, rotors);
  EXPECT_GT(rotors[0].p_flu_m.x(), 0.0);
  EXPECT_LT(rotors[0].p_flu_m.y(), 0.0) << "rotor 0 (motor 1) is front right";
  const double t = 1.0;
  const QuadWrench level = frame.wrench({t, t, t, t});
  EXPECT_NEAR(level.torque_flu.norm(), 0.0, 1e-12) << "equal thrusts: no torque";
  // Rotors 1 (rear left) and 2 (front left) harder: roll to the right (FLU x positive).
  EXPECT_GT(frame.wrench({0, t, t, 0}).torque_flu.x(), 0.0);
  // Rotors 0 and 2 (the front pair) harder: nose up (FLU y negative).
  EXPECT_LT(frame.wrench({t, 0, t, 0}).torque_flu.y(), 0.0);
  // Rotors 0 and 1 turn counter-clockwise (CA_ROTORn_KM > 0): their drag yaws the body
  // clockwise, negative about FLU z.
  EXPECT_LT(frame.wrench({t, t, 0, 0}).torque_flu.z(), 0.0);
}

TEST(Px4SitlConfig, AnEnvironmentVariableThatNamesNothingFindsNothing) {
  const char* old = std::getenv("HOMEWARD_PX4_SITL");
  const std::string saved = old != nullptr ? old : "";
  setenv("HOMEWARD_PX4_SITL", "/nonexistent/bin/px4", 1);
  EXPECT_EQ(find_px4_sitl(Px4SitlConfig{}), "") << "a typo must not fall back to another binary";
  if (old != nullptr) {
    setenv("HOMEWARD_PX4_SITL", saved.c_str(), 1);
  } else {
    unsetenv("HOMEWARD_PX4_SITL");
  }
  EXPECT_EQ(px4_airframe_file("/nonexistent/etc", "none_iris"), "");
}

}  // namespace
}  // namespace homeward::hil
