// The autopilots' own firmware on the wall clock (ArduPilot's, then PX4's), as a user bench-tests a
// companion computer against their flight controller: homeward-mission --realtime --autopilot sitl
// starts RouDi, homeward-hil (the world, and ArduCopter SITL answered on the wall clock),
// homeward-perception and homeward-control (SCHED_FIFO where granted) on a pseudo-terminal bridged
// to SITL's SERIAL1. What the user would see go wrong: the vehicle not home, the firmware's modes
// not the ones homeward asked for, the parameters not read, no latency figures, or a fault row
// whose failsafe does not happen.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "../tool_run.hpp"
#include "homeward/hil/px4_sitl_config.hpp"
#include "homeward/hil/sitl_config.hpp"

namespace homeward::hil {
namespace {

namespace fs = std::filesystem;

#define SKIP_WITHOUT_SITL()                                                                    \
  if (find_ardupilot_sitl(SitlConfig{}).empty()) {                                             \
    GTEST_SKIP() << "ArduPilot SITL not found: set HOMEWARD_ARDUPILOT_SITL to the arducopter " \
                    "binary (or place it at ../shared/tools/ardupilot-sitl/)";                 \
  }

std::string fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  return dir.string();
}

std::string mission(const std::string& arguments) {
  return std::string(HOMEWARD_MISSION_BIN) + " --realtime --autopilot sitl --quiet " + arguments;
}

bool has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

TEST(RealtimeSitl, TheDeployedProcessesFlyArduPilotsFirmwareHomeOnTheWallClock) {
  SKIP_WITHOUT_SITL();
  const std::string out = fresh_dir("homeward-realtime-sitl");
  const auto run = test::run_tool(mission("--scenario " + std::string(HOMEWARD_SOURCE_DIR) +
                                          "/config/scenarios/sitl-short.yaml --out " + out));
  const std::string report = test::file_contents(out + "/report.json");
  ASSERT_FALSE(report.empty()) << run.output;
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_TRUE(has(report, "\"mode\": \"realtime\"")) << report;
  EXPECT_TRUE(has(report, "\"result\": \"home\"")) << run.output;
  // SITL's SERIAL1 on a serial device, and its own mode changes: AUTO for the learn,
  // GUIDED_NOGPS for the return, no EKF failsafe LAND.
  EXPECT_TRUE(has(report, "companion wired to SERIAL1 (pseudo-terminal)")) << report;
  EXPECT_TRUE(has(report, "-> AUTO\"")) << report;
  EXPECT_TRUE(has(report, "AUTO -> GUIDED_NOGPS\"")) << report;
  EXPECT_FALSE(has(report, "-> LAND\"")) << report;
  // The firmware's parameters as the ground station was told them (airsim-quadX.parm's climb
  // rates), and the latencies from capture to command and from command to wire measured.
  EXPECT_TRUE(has(report, "\"parameters_read\": \"WPNAV_SPEED_UP=400 WPNAV_SPEED_DN=300"))
      << report;
  EXPECT_FALSE(has(report, "\"capture_to_command_ms\": {\"p50\": null")) << report;
  EXPECT_FALSE(has(report, "\"command_to_wire_us\": {\"p50\": null")) << report;
  EXPECT_TRUE(fs::exists(out + "/sitl/arducopter.log"));
  EXPECT_TRUE(fs::exists(out + "/logs/control.log"));
}

// A SIGKILL to homeward-control mid-return: the firmware's GUID_TIMEOUT levels the vehicle in
// GUIDED_NOGPS (the bench reports it from the attitude targets it stopped seeing) and the row
// passes with the drift that cost.
TEST(RealtimeSitl, AControlKillIsCaughtByTheFirmwaresGuidedTimeout) {
  SKIP_WITHOUT_SITL();
  const std::string out = fresh_dir("homeward-realtime-sitl-faults");
  const auto run = test::run_tool(mission("--faults control_kill --out " + out));
  const std::string faults = test::file_contents(out + "/faults.json");
  ASSERT_FALSE(faults.empty()) << run.output;
  EXPECT_EQ(run.status, 0) << run.output << faults;
  EXPECT_TRUE(has(faults, "\"type\": \"control_kill\"")) << faults;
  EXPECT_TRUE(has(faults, "\"matrix_pass\": true")) << faults;
  EXPECT_TRUE(has(faults, "\"backend\": \"sitl\", \"perception\": \"process\"")) << faults;
  const std::string report = test::file_contents(out + "/control_kill/report.json");
  EXPECT_TRUE(has(report, "GUID_TIMEOUT: no attitude target")) << report;
}

// PX4's own firmware on the wall clock: homeward-control's serial line, bridged by the bench to
// a MAVLink instance PX4 runs on a pseudo-terminal (`mavlink start -d`), as a companion wired
// to a flight controller's TELEM2. What the user would see go wrong: the vehicle not home, the
// learn not PX4's AUTO.MISSION or the return not OFFBOARD, PX4's failsafe landing it, PX4's
// parameters not read, or no ULog of PX4's own.
TEST(RealtimeSitl, TheDeployedProcessesFlyPx4sFirmwareHomeOverASerialLine) {
  if (find_px4_sitl(Px4SitlConfig{}).empty()) {
    GTEST_SKIP() << "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place it "
                    "at ../shared/tools/px4-sitl/bin/px4)";
  }
  const std::string out = fresh_dir("homeward-realtime-px4-sitl");
  const auto run = test::run_tool(mission("--scenario " + std::string(HOMEWARD_SOURCE_DIR) +
                                          "/config/scenarios/faults-base-px4.yaml --out " + out));
  const std::string report = test::file_contents(out + "/report.json");
  ASSERT_FALSE(report.empty()) << run.output;
  EXPECT_EQ(run.status, 0) << run.output;
  EXPECT_TRUE(has(report, "\"result\": \"home\"")) << run.output;
  EXPECT_TRUE(has(report, "companion wired to PX4's serial MAVLink")) << report;
  EXPECT_TRUE(has(report, "-> AUTO.MISSION\"")) << report;
  EXPECT_TRUE(has(report, "-> OFFBOARD\"")) << report;
  EXPECT_FALSE(has(report, "-> AUTO.LAND")) << report;
  EXPECT_TRUE(has(report, "\"parameters_read\": \"COM_OF_LOSS_T=1 COM_OBL_RC_ACT=1")) << report;
  EXPECT_FALSE(has(report, "\"capture_to_command_ms\": {\"p50\": null")) << report;
  EXPECT_TRUE(fs::exists(out + "/px4/px4.log"));
  EXPECT_TRUE(fs::exists(out + "/px4/log")) << "PX4's ULog folder";
}

}  // namespace
}  // namespace homeward::hil
