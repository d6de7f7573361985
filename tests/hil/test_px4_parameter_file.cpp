// The PX4 parameters a SITL run sets, from config/px4/homeward.params (QGroundControl's file
// format, what a user loads) and the scenario. What a user would see go wrong: a typo in the
// file flown as if it were not there, the scenario's value losing to the file's, or PX4 on a
// system id homeward does not talk to.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "homeward/hil/px4_parameter_file.hpp"
#include "homeward/hil/px4_sitl.hpp"

namespace homeward::hil {
namespace {

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name + "-" + std::to_string(getpid());
  std::ofstream(path) << text;
  return path;
}

double value_of(const std::vector<Px4Parameter>& ps, const std::string& name) {
  for (const auto& p : ps) {
    if (p.name == name) {
      return p.value;
    }
  }
  return -12345.0;
}

TEST(Px4ParameterFile, ReadsQGroundControlsColumnsAndSkipsComments) {
  const std::string path =
      write_file("qgc.params",
                 "# Onboard parameters\n#\n1\t1\tCOM_OF_LOSS_T\t1.500000000000000000\t9\n"
                 "1 1 COM_RCL_EXCEPT 4 6\n\n");
  const auto ps = read_px4_parameter_file(path);
  ASSERT_EQ(ps.size(), 2u);
  EXPECT_EQ(ps[0].name, "COM_OF_LOSS_T");
  EXPECT_DOUBLE_EQ(ps[0].value, 1.5);
  EXPECT_DOUBLE_EQ(ps[1].value, 4.0);
}

TEST(Px4ParameterFile, AMalformedLineIsReportedWithItsFileAndLine) {
  const std::string path =
      write_file("bad.params", "1\t1\tCOM_OF_LOSS_T\t1\t9\n1\t1\tNAV_DLL_ACT 0\n");
  try {
    read_px4_parameter_file(path);
    FAIL() << "a line without its type was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_px4_parameter_file(path + ".missing"), std::runtime_error);
}

TEST(Px4ParameterFile, TheShippedFileReadsAndSetsWhatHomewardNeeds) {
  const auto ps = read_px4_parameter_file(px4_homeward_params_path());
  EXPECT_DOUBLE_EQ(value_of(ps, "COM_RCL_EXCEPT"), 4.0) << "RC loss must not end OFFBOARD";
  EXPECT_DOUBLE_EQ(value_of(ps, "EKF2_HGT_REF"), 0.0) << "the barometer outlives GPS";
}

TEST(Px4SitlParameters, TheScenariosValuesWinAndPx4TalksAsSystemOne) {
  FirmwareParams scenario;
  scenario.of_loss_timeout_s = 2.5;
  scenario.px4_given = {"COM_OF_LOSS_T"};
  const auto ps = px4_sitl_parameters(scenario);
  EXPECT_DOUBLE_EQ(value_of(ps, "COM_OF_LOSS_T"), 2.5);
  EXPECT_DOUBLE_EQ(value_of(ps, "MAV_SYS_ID"), 1.0);
  EXPECT_DOUBLE_EQ(value_of(ps, "COM_RCL_EXCEPT"), 4.0) << "the file's, which it did not set";
  int count = 0;
  for (const auto& p : ps) {
    count += p.name == "COM_OF_LOSS_T";
  }
  EXPECT_EQ(count, 1) << "replaced, not set twice";
}

}  // namespace
}  // namespace homeward::hil
