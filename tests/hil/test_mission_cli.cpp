// homeward-mission refuses what it cannot do before it flies or writes anything: an --out that
// holds files (an earlier run's report and map would be replaced without a word) unless
// --force, and a fault kind it does not know (it used to fly nothing and exit 0).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "../flightlog/crafted_ulog.hpp"
#include "../tool_run.hpp"

namespace homeward::hil {
namespace {

namespace fs = std::filesystem;

using test::file_contents;
using test::ToolRun;

ToolRun mission(const std::string& args) {
  return test::run_tool(std::string(HOMEWARD_MISSION_BIN) + " " + args);
}

std::string contents(const fs::path& path) { return file_contents(path.string()); }

TEST(MissionCli, AnOutDirectoryThatHoldsFilesIsRefusedAndLeftAsItWas) {
  const fs::path out =
      fs::path(::testing::TempDir()) / ("homeward_cli_out_" + std::to_string(getpid()));
  fs::remove_all(out);
  fs::create_directories(out / "map");
  std::ofstream(out / "map" / "graph-0000.log") << "an earlier run's map";
  std::ofstream(out / "report.json") << "{}";
  const ToolRun r = mission(
      "--scenario " HOMEWARD_SOURCE_DIR "/config/scenarios/ci-short.yaml --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("holds files"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
  EXPECT_EQ(contents(out / "map" / "graph-0000.log"), "an earlier run's map");
  EXPECT_EQ(contents(out / "report.json"), "{}");
  fs::remove_all(out);
}

TEST(MissionCli, AnUnknownFaultKindIsRefusedWithTheKnownOnes) {
  const fs::path out =
      fs::path(::testing::TempDir()) / ("homeward_cli_faults_" + std::to_string(getpid()));
  fs::remove_all(out);
  const ToolRun r = mission("--faults nosuchfault --scenario " HOMEWARD_SOURCE_DIR
                            "/config/scenarios/faults-base.yaml --out " +
                            out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("no fault kind 'nosuchfault'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("perception_kill_learn"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "nothing written";
}

}  // namespace
// homeward-render-bench, beside homeward-mission in the same bin/: --frames 0 segfaulted, and
// --kitti into an existing dataset replaced its calib.txt and poses.txt.
std::string render_bench() {
  const std::string mission = HOMEWARD_MISSION_BIN;
  return mission.substr(0, mission.rfind('/') + 1) + "homeward-render-bench";
}

TEST(RenderBenchCli, NoFramesIsRefusedAndAnExistingDatasetIsLeftAsItWas) {
  const test::ToolRun none = test::run_tool(render_bench() + " --frames 0");
  EXPECT_NE(none.status, 0);
  EXPECT_NE(none.output.find("--frames"), std::string::npos) << none.output;
  const fs::path dir = fs::temp_directory_path() / "homeward-render-bench-existing";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "calib.txt") << "P0: the user's own calibration\n";
  const std::string before = test::file_contents((dir / "calib.txt").string());
  const test::ToolRun over = test::run_tool(render_bench() + " --frames 2 --kitti " + dir.string());
  EXPECT_EQ(over.status, 2) << over.output;
  EXPECT_NE(over.output.find("not empty"), std::string::npos) << over.output;
  EXPECT_EQ(test::file_contents((dir / "calib.txt").string()), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);
  fs::remove_all(dir);
}

// homeward-log plot on a control_cycle format without the fields the plots read segfaulted: it
// now says which are missing and draws what it can.
TEST(LogCli, APlotOfALogWithoutTheFieldsItReadsSaysSoAndDoesNotCrash) {
  const fs::path dir = fs::temp_directory_path() / "homeward-log-malformed";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::pair<char, std::string>> messages = {
      {'F', "control_cycle:uint64_t timestamp;"}, {'A', test::subscription(1, "control_cycle")}};
  for (uint64_t t = 0; t < 5; ++t) {
    const uint64_t us = t * 20000;
    messages.push_back({'D', test::data(1, std::string(reinterpret_cast<const char*>(&us), 8))});
  }
  std::ofstream(dir / "control.ulg", std::ios::binary) << test::craft_ulog(messages);
  const std::string mission = HOMEWARD_MISSION_BIN;
  const std::string log_tool = mission.substr(0, mission.rfind('/') + 1) + "homeward-log";
  const test::ToolRun r = test::run_tool(log_tool + " plot " + (dir / "control.ulg").string() +
                                         " --out " + (dir / "plots").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("no field state"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// homeward-log plot (default --out .) replaced a mission report's figures, drawn from ground
// truth a flight log cannot redraw: now the figures it would write are checked first, and one
// that is there is replaced only with --force.
TEST(LogCli, APlotNeverReplacesFiguresWithoutForce) {
  const fs::path dir = fs::temp_directory_path() / "homeward-log-no-overwrite";
  fs::remove_all(dir);
  fs::create_directories(dir / "report");
  std::vector<std::pair<char, std::string>> messages = {
      {'F', "control_cycle:uint64_t timestamp;"}, {'A', test::subscription(1, "control_cycle")}};
  const uint64_t us = 0;
  messages.push_back({'D', test::data(1, std::string(reinterpret_cast<const char*>(&us), 8))});
  std::ofstream(dir / "control.ulg", std::ios::binary) << test::craft_ulog(messages);
  std::ofstream(dir / "report" / "cross_track.png") << "the report's figure";
  const std::string mission = HOMEWARD_MISSION_BIN;
  const std::string plot = mission.substr(0, mission.rfind('/') + 1) + "homeward-log plot " +
                           (dir / "control.ulg").string() + " --out " + (dir / "report").string();
  const test::ToolRun refused = test::run_tool(plot);
  EXPECT_EQ(refused.status, 1) << refused.output;
  EXPECT_NE(refused.output.find("already holds cross_track.png"), std::string::npos)
      << refused.output;
  EXPECT_EQ(contents(dir / "report" / "cross_track.png"), "the report's figure");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "report"), fs::directory_iterator{}), 1)
      << "no figure drawn beside it either";
  const test::ToolRun forced = test::run_tool(plot + " --force");
  EXPECT_EQ(forced.status, 0) << forced.output;
  EXPECT_NE(contents(dir / "report" / "cross_track.png"), "the report's figure");
  fs::remove_all(dir);
}

}  // namespace homeward::hil
