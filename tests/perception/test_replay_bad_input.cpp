// homeward-replay never deletes or overwrites what it did not make in the run: a benchmark's
// --map that holds files is refused (and with --force only its own files come and go), a learn
// into a map refuses unless --append, a failed run leaves the previous trajectory and no partial
// map. The dataset is written here (a random texture; how well VO does on it does not matter to
// what is checked), so these run without the shared data.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../tool_run.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/map_writer_lock.hpp"

namespace homeward {
namespace {

namespace fs = std::filesystem;

using test::file_contents;
using test::ToolRun;

ToolRun replay(const std::string& args) {
  return test::run_tool(std::string(HOMEWARD_REPLAY_BIN) + " " + args);
}

std::string contents(const fs::path& path) { return file_contents(path.string()); }

class ReplayBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::path(::testing::TempDir()) / ("homeward_replay_bad_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "data" / "image_0");
    fs::create_directories(root_ / "data" / "image_1");
    // One random texture, seen 4 px apart by the two eyes (a plane 3 m away) and moving 2 px
    // a frame: enough for stereo landmarks and a map.
    cv::Mat texture(96, 160, CV_8UC1);
    cv::RNG rng(1);
    rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.8);
    for (int i = 0; i < 4; ++i) {
      char file[16];
      std::snprintf(file, sizeof(file), "%06d.png", i);
      const cv::Mat left = texture(cv::Rect(10 + 2 * i, 0, 128, 96));
      const cv::Mat right = texture(cv::Rect(14 + 2 * i, 0, 128, 96));
      cv::imwrite((root_ / "data" / "image_0" / file).string(), left);
      cv::imwrite((root_ / "data" / "image_1" / file).string(), right);
    }
    std::ofstream(root_ / "data" / "calib.txt") << "P0: 100 0 64 0 0 100 48 0 0 0 1 0\n"
                                                   "P1: 100 0 64 -12 0 100 48 0 0 0 1 0\n";
    std::ofstream(root_ / "previous.tum") << "a trajectory from an earlier run\n";
  }
  void TearDown() override { fs::remove_all(root_); }

  // A learn whose trajectory replaces previous.tum if it succeeds (--force: it is there).
  std::string learn(const std::string& extra) const {
    return "learn --dataset kitti:" + (root_ / "data").string() + " --trajectory " +
           (root_ / "previous.tum").string() + " --force " + extra;
  }
  bool leftovers() const {
    for (const auto& e : fs::recursive_directory_iterator(root_)) {
      if (e.path().string().find(".partial-") != std::string::npos) {
        return true;
      }
    }
    return false;
  }

  fs::path root_;
};

TEST_F(ReplayBadInput, MemoryRefusesADirectoryThatHoldsFilesAndForceTouchesOnlyItsOwn) {
  const fs::path victim = root_ / "victim";
  fs::create_directories(victim / "sub");
  std::ofstream(victim / "thesis.txt") << "precious";
  const std::string args =
      "memory --keyframes 20 --landmarks 10 --resident 4 --map " + victim.string();
  const ToolRun refused = replay(args);
  EXPECT_NE(refused.status, 0);
  EXPECT_NE(refused.output.find("holds files"), std::string::npos) << refused.output;
  EXPECT_EQ(contents(victim / "thesis.txt"), "precious");
  EXPECT_TRUE(fs::is_directory(victim / "sub"));

  const ToolRun forced = replay(args + " --force");
  EXPECT_EQ(forced.status, 0) << forced.output;
  EXPECT_EQ(contents(victim / "thesis.txt"), "precious");
  EXPECT_TRUE(fs::is_directory(victim / "sub"));
  EXPECT_EQ(std::distance(fs::directory_iterator(victim), fs::directory_iterator()), 2)
      << "the benchmark's own files are gone, the rest is as it was";
}

TEST_F(ReplayBadInput, LearnRefusesAMapThatIsThereUnlessAppending) {
  const fs::path map = root_ / "map";
  const ToolRun first = replay(learn("--map " + map.string()));
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string segment = contents(map / "graph-0000.log");
  const std::string trajectory = contents(root_ / "previous.tum");
  ASSERT_FALSE(segment.empty());

  const ToolRun again = replay(learn("--map " + map.string()));
  EXPECT_NE(again.status, 0);
  EXPECT_NE(again.output.find("holds a map (1 segments)"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("--append"), std::string::npos);
  EXPECT_EQ(contents(map / "graph-0000.log"), segment);
  EXPECT_EQ(contents(root_ / "previous.tum"), trajectory);
  EXPECT_FALSE(fs::exists(map / "graph-0001.log"));

  const ToolRun appended = replay(learn("--map " + map.string() + " --append"));
  EXPECT_EQ(appended.status, 0) << appended.output;
  EXPECT_EQ(contents(map / "graph-0000.log"), segment) << "an earlier segment is never written";
  EXPECT_TRUE(fs::exists(map / "graph-0001.log"));
  EXPECT_FALSE(leftovers());
}

// One writer per map: a map another process writes (here this test holds its lock) is refused
// at once, naming the holder's pid, and not a byte of it changes; then it is free again.
TEST_F(ReplayBadInput, AMapAnotherProcessWritesIsRefusedNamingItsPid) {
  const fs::path map = root_ / "map";
  ASSERT_EQ(replay(learn("--map " + map.string())).status, 0);
  const std::string segment = contents(map / "graph-0000.log");
  {
    perception::MapWriterLock held(map.string());
    const ToolRun r = replay(learn("--map " + map.string() + " --append"));
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(
        r.output.find("is being written by another process (pid " + std::to_string(getpid()) + ","),
        std::string::npos)
        << r.output;
    EXPECT_EQ(contents(map / "graph-0000.log"), segment);
    EXPECT_FALSE(fs::exists(map / "graph-0001.log"));
    const ToolRun fresh = replay(learn("--map " + (root_ / "other").string()));
    EXPECT_EQ(fresh.status, 0) << "another map is not locked: " << fresh.output;
  }
  EXPECT_EQ(replay(learn("--map " + map.string() + " --append")).status, 0);
  EXPECT_FALSE(leftovers());
}

// The number after "N vertices loaded from" in a run's log (0 if it loaded none), and the
// total of its summary line "map M: T vertices".
std::size_t number_before(const std::string& text, const std::string& what) {
  const auto at = text.find(what);
  if (at == std::string::npos) {
    return 0;
  }
  const auto start = text.find_last_of(' ', at - 1) + 1;
  return std::stoul(text.substr(start, at - start));
}

// Two appends at once both exited 0, numbered their vertices from the same last vertex, and the
// map loaded with a third of its vertices missing. Now one of two overlapping appends is
// refused, and the map holds every vertex of every run that exited 0.
TEST_F(ReplayBadInput, TwoAppendsAtOnceLeaveEveryVertexOfEveryRunThatSucceeded) {
  const fs::path map = root_ / "map";
  ASSERT_EQ(replay(learn("--map " + map.string())).status, 0);
  perception::PoseGraph before;
  const std::size_t v0 = perception::MapStore::load(map.string(), before, false).vertices;
  // Paced at 4 Hz, each run lasts about a second: the two overlap.
  std::string both;
  for (const char* run : {"a", "b"}) {
    both += "( " + std::string(HOMEWARD_REPLAY_BIN) +
            " learn --dataset kitti:" + (root_ / "data").string() + " --trajectory " +
            (root_ / run).string() + ".tum --threaded 4 --map " + map.string() + " --append > " +
            (root_ / run).string() + ".txt 2>&1; echo $? > " + (root_ / run).string() + ".rc ) & ";
  }
  ASSERT_EQ(std::system(("bash -c '" + both + "wait'").c_str()), 0);
  std::size_t expected = v0;
  int succeeded = 0;
  for (const char* run : {"a", "b"}) {
    const std::string output = contents(root_ / (std::string(run) + ".txt"));
    const int rc = std::stoi(contents(root_ / (std::string(run) + ".rc")));
    if (rc == 0) {
      ++succeeded;
      expected += number_before(output, " vertices, ") - number_before(output, " vertices loaded");
    } else {
      EXPECT_NE(output.find("is being written by another process (pid"), std::string::npos)
          << output;
    }
  }
  EXPECT_GE(succeeded, 1);
  std::printf("%d of 2 overlapping appends exited 0\n", succeeded);
  perception::PoseGraph after;
  const auto report = perception::MapStore::load(map.string(), after, false);
  EXPECT_TRUE(report.problems.empty()) << report.problems.front();
  EXPECT_EQ(report.vertices, expected) << succeeded << " runs exited 0";
  EXPECT_GT(report.vertices, v0);
}

// SIGTERM mid-learn left NAME.partial-PID files behind without a word. Now SIGTERM and SIGINT
// end the learn at the next frame: the map as far as it got is put in place, durable and
// loadable, and said; no temporary is left; the trajectory is as it was; exit 128 + signal.
TEST_F(ReplayBadInput, ASignalMidLearnKeepsTheMapAsFarAsItGotAndLeavesNoTemporaries) {
  for (const char* signal_name : {"TERM", "INT"}) {
    const fs::path map = root_ / (std::string("map-") + signal_name);
    // Paced at 1 Hz, the 4 frames take 4 s; the signal comes once the first vertex is on disk.
    const std::string script = std::string(HOMEWARD_REPLAY_BIN) + " " +
                               learn("--threaded 1 --map " + map.string()) + " & p=$!; until ls " +
                               map.string() + ".partial-*/graph-0000.log >/dev/null 2>&1; do " +
                               "sleep 0.02; done; t0=$(date +%s%N); kill -" + signal_name +
                               " $p; wait $p; rc=$?; echo \"exited $rc after $(( ($(date +%s%N) - "
                               "t0) / 1000000 )) ms\"; " +
                               "exit $rc";
    const ToolRun r = test::run_tool("bash -c '" + script + "'");
    const int signal_number = std::string(signal_name) == "TERM" ? 15 : 2;
    EXPECT_EQ(r.status, 128 + signal_number) << r.output;
    EXPECT_NE(r.output.find(std::string("interrupted by SIG") + signal_name), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("the map as far as it got is in place at " + map.string()),
              std::string::npos)
        << r.output;
    std::printf("SIG%s: %s", signal_name, r.output.substr(r.output.rfind("exited")).c_str());
    perception::PoseGraph graph;
    const auto report = perception::MapStore::load(map.string(), graph, true);
    EXPECT_TRUE(report.problems.empty()) << report.problems.front();
    EXPECT_GE(report.vertices, 1u);
    EXPECT_FALSE(leftovers()) << "a temporary was left behind";
    EXPECT_EQ(contents(root_ / "previous.tum"), "a trajectory from an earlier run\n");
  }
}

// Outputs are checked before the work: a directory named as the trajectory or the return's
// CSV failed only after the whole run (the learned map thrown away), and an existing file was
// replaced without a word (a --trajectory that is KITTI's poses.txt).
TEST_F(ReplayBadInput, OutputsAreCheckedBeforeTheRunAndNothingIsReplacedWithoutForce) {
  const std::string data = "--dataset kitti:" + (root_ / "data").string();
  const ToolRun existing =
      replay("learn " + data + " --trajectory " + (root_ / "previous.tum").string() + " --map " +
             (root_ / "map").string());
  EXPECT_EQ(existing.status, 1);
  EXPECT_NE(existing.output.find("previous.tum: exists (an earlier run's?); give --force"),
            std::string::npos)
      << existing.output;
  fs::create_directory(root_ / "a-dir");
  const ToolRun dir = replay("learn " + data + " --trajectory " + (root_ / "a-dir").string());
  EXPECT_EQ(dir.status, 1);
  EXPECT_NE(dir.output.find("a-dir: is a directory; a file to write is expected"),
            std::string::npos)
      << dir.output;
  const ToolRun no_parent =
      replay("learn " + data + " --trajectory " + (root_ / "nowhere" / "t.tum").string());
  EXPECT_NE(no_parent.output.find("nowhere is not a directory"), std::string::npos)
      << no_parent.output;
  EXPECT_FALSE(fs::exists(root_ / "map")) << "nothing was learned before the refusal";
  ASSERT_EQ(replay(learn("--map " + (root_ / "map").string())).status, 0);
  const ToolRun out_dir = replay("return " + data + " --map " + (root_ / "map").string() +
                                 " --out " + (root_ / "a-dir").string());
  EXPECT_EQ(out_dir.status, 1);
  EXPECT_NE(out_dir.output.find("--out " + (root_ / "a-dir").string() + ": is a directory"),
            std::string::npos)
      << out_dir.output;
  EXPECT_EQ(out_dir.output.find("frames"), std::string::npos) << "refused before the pass";
  EXPECT_TRUE(fs::is_empty(root_ / "a-dir"));
  EXPECT_FALSE(leftovers());
}

// "refine: false" in a --config file changed nothing: the flag's default overrode it.
TEST_F(ReplayBadInput, RefineFalseInTheConfigurationIsHonoured) {
  std::ofstream(root_ / "perception.yaml") << "refine: false\n";
  const ToolRun r = replay(learn("--config " + (root_ / "perception.yaml").string()));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("windowed refinement by"), std::string::npos) << r.output;
  const ToolRun on = replay(learn(""));
  EXPECT_NE(on.output.find("windowed refinement by"), std::string::npos) << on.output;
}

TEST_F(ReplayBadInput, AFailedRunLeavesThePreviousTrajectoryUntouched) {
  std::ofstream(root_ / "a-file") << "not a directory";
  const ToolRun r = replay(learn("--map " + (root_ / "a-file").string()));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("a-file: --map must name a directory"), std::string::npos) << r.output;
  EXPECT_EQ(contents(root_ / "previous.tum"), "a trajectory from an earlier run\n");
  EXPECT_EQ(contents(root_ / "a-file"), "not a directory");
}

TEST_F(ReplayBadInput, ACorruptImageMidRunLeavesNoPartialMapAndThePreviousTrajectory) {
  std::ofstream(root_ / "data" / "image_0" / "000002.png", std::ios::trunc) << "not a PNG";
  const fs::path map = root_ / "map";
  const ToolRun r = replay(learn("--map " + map.string()));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("image_0/000002.png: cannot be decoded"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(map)) << "a failed run leaves no partial map";
  EXPECT_FALSE(leftovers());
  EXPECT_EQ(contents(root_ / "previous.tum"), "a trajectory from an earlier run\n");

  const ToolRun skipped = replay(learn("--map " + map.string() + " --skip-bad-frames"));
  EXPECT_EQ(skipped.status, 0) << skipped.output;
  EXPECT_NE(skipped.output.find("1 undecodable frames skipped"), std::string::npos)
      << skipped.output;
  EXPECT_TRUE(fs::exists(map / "graph-0000.log"));
  EXPECT_NE(contents(root_ / "previous.tum"), "a trajectory from an earlier run\n");
}

// A disk that fills during the learn (here a 2 KiB file-size limit, with SIGXFSZ ignored so that
// the writes fail as on a full disk): the run said one line, exited 0 and put the partial map in
// place as if whole. Now it says how much reached the disk, exits 1, and puts nothing in place.
TEST_F(ReplayBadInput, AMapThatCannotBeStoredWholeIsAFailureAndNothingIsPutInPlace) {
  const fs::path map = root_ / "map";
  const ToolRun r = test::run_tool("bash -c \"trap '' XFSZ; ulimit -f 2; exec " +
                                   std::string(HOMEWARD_REPLAY_BIN) + " " +
                                   learn("--map " + map.string()) + "\"");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("could not be stored whole"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vertices made are on disk"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(map)) << "a partial map put in place as if whole";
  EXPECT_FALSE(leftovers());
  EXPECT_EQ(contents(root_ / "previous.tum"), "a trajectory from an earlier run\n");
}

TEST_F(ReplayBadInput, ArgumentsOutsideTheirRangeSayWhatWasExpected) {
  const ToolRun range = replay(learn("--frames 100:200"));
  EXPECT_NE(range.status, 0);
  EXPECT_NE(range.output.find("has 4 frames (0:4)"), std::string::npos) << range.output;
  const ToolRun stride = replay(learn("--frames 0:5:-1"));
  EXPECT_NE(stride.status, 0);
  EXPECT_NE(stride.output.find("frame range '0:5:-1'"), std::string::npos) << stride.output;
  const ToolRun size = replay(learn("--resize 672"));
  EXPECT_NE(size.status, 0);
  EXPECT_NE(size.output.find("image size '672'"), std::string::npos) << size.output;
  EXPECT_EQ(contents(root_ / "previous.tum"), "a trajectory from an earlier run\n");
}

}  // namespace
}  // namespace homeward
