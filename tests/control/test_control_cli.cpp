// homeward-control's command-line overrides are applied over the configuration file and then
// validated with it, before anything connects: --return-speed 1000 was accepted, -5 silently
// ignored, and --altitude-offset nan flown.

#include <gtest/gtest.h>

#include <string>

#include "../tool_run.hpp"

namespace homeward::control {
namespace {

TEST(ControlCli, OverridesAreValidatedAfterTheyAreApplied) {
  struct Case {
    const char* args;
    const char* says;
  };
  const Case cases[] = {
      {"--return-speed 1000", "follower.speed_mps: must be in (0, 20] m/s"},
      {"--return-speed -5", "follower.speed_mps: must be in (0, 20] m/s"},
      {"--return-speed nan", "follower.speed_mps: must be in (0, 20] m/s"},
      {"--altitude-offset nan", "follower.altitude_offset_m: must be in [-10, 50] m"},
      {"--altitude-offset 5000", "follower.altitude_offset_m: must be in [-10, 50] m"},
  };
  for (const Case& c : cases) {
    const test::ToolRun r =
        test::run_tool(std::string(HOMEWARD_CONTROL_BIN) +
                       " --config " HOMEWARD_CONFIG_DIR "/control.yaml " + c.args);
    EXPECT_EQ(r.status, 1) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find("with the command line: " + std::string(c.says)), std::string::npos)
        << c.args << ": " << r.output;
    EXPECT_EQ(r.output.find("RouDi"), std::string::npos) << "checked before connecting";
  }
}

}  // namespace
}  // namespace homeward::control
