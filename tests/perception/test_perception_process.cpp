// homeward-perception as a process, with homeward-camera feeding it real KITTI frames through
// RouDi: it builds a map while control's VehicleState says map, and after a restart (a new
// process, the map only on disk) it finds its place on the route again when told to localize,
// and publishes localized snapshots while the frames come back in reverse.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../drivers/shared_data.hpp"
#include "../ipc/roudi_fixture.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/map_writer_lock.hpp"
#include "rendered_sequence.hpp"

namespace homeward::perception {
namespace {

class PerceptionProcess : public test::RoudiTest {};

struct Seen {
  int snapshots = 0;
  int vo_ok = 0;
  int localized = 0;
  ipc::Phase phase = ipc::Phase::kIdle;
};

Seen watch(ipc::Subscriber<ipc::LocalizationSnapshot>& sub, pid_t camera, int64_t timeout_ns) {
  Seen seen;
  const int64_t deadline = monotonic_now_ns() + timeout_ns;
  int status = 0;
  while (monotonic_now_ns() < deadline) {
    const bool got = sub.take([&](const ipc::LocalizationSnapshot& s) {
      ++seen.snapshots;
      seen.vo_ok += s.vo_ok;
      seen.localized += s.localized;
      seen.phase = s.phase;
    });
    if (!got) {
      if (waitpid(camera, &status, WNOHANG) == camera) {
        usleep(500000);  // the last frames' snapshots
        while (sub.take([&](const ipc::LocalizationSnapshot& s) {
          ++seen.snapshots;
          seen.vo_ok += s.vo_ok;
          seen.localized += s.localized;
        })) {
        }
        break;
      }
      usleep(2000);
    }
  }
  return seen;
}

// Learns frames 0-29 of a KITTI-layout sequence through homeward-camera, stops the process,
// and flies the odd frames back reversed through a new one that has the map only on disk.
void learn_restart_return(const std::string& dataset_dir) {
  const std::string map = ::testing::TempDir() + "homeward_process_map_" + std::to_string(getpid());
  std::filesystem::remove_all(map);
  const std::string kitti = "kitti:" + dataset_dir;
  ipc::Subscriber<ipc::LocalizationSnapshot> sub(ipc::topics::kLocalizationSnapshot,
                                                 ipc::SubscriberOptions{.queue_capacity = 64});
  // Control's side: what perception is to do, in VehicleState (as homeward-control publishes).
  ipc::Publisher<ipc::VehicleState> control_pub(ipc::topics::kVehicleState);
  ipc::VehicleState state;

  // Learn on frames 0-29.
  pid_t perception = test::spawn_process({HOMEWARD_PERCEPTION_BIN, "--map", map});
  ASSERT_GT(perception, 0);
  ASSERT_TRUE(control_pub.wait_for_subscribers(20 * kNsPerSecond));
  state.control_state = ipc::ControlState::kIdle;
  control_pub.publish_copy(state);  // control was up before the learn: a new route
  usleep(100000);
  state.control_state = ipc::ControlState::kLearn;
  state.perception_mode = ipc::PerceptionMode::kMap;
  control_pub.publish_copy(state);
  ASSERT_TRUE(sub.wait_for_subscription(20 * kNsPerSecond));
  usleep(300000);
  pid_t camera = test::spawn_process(
      {HOMEWARD_CAMERA_BIN, "--source", kitti, "--frames", "0:30", "--speed", "0.5"});
  const Seen learned = watch(sub, camera, 60 * kNsPerSecond);
  kill(perception, SIGTERM);
  EXPECT_EQ(test::wait_process(perception, 20 * kNsPerSecond), 0);
  EXPECT_GE(learned.snapshots, 25);
  EXPECT_GE(learned.vo_ok, learned.snapshots - 2);
  EXPECT_EQ(learned.phase, ipc::Phase::kLearn);
  PoseGraph graph;
  const auto report = MapStore::load(map, graph, false);
  EXPECT_TRUE(report.problems.empty());
  EXPECT_GE(graph.vertex_count(), 10u);

  // A new process: the map only on disk; the frames come back the other way.
  perception = test::spawn_process({HOMEWARD_PERCEPTION_BIN, "--map", map});
  ASSERT_TRUE(wait_until([&] { return control_pub.has_subscribers(); }, 20 * kNsPerSecond));
  usleep(300000);
  state.control_state = ipc::ControlState::kReturn;
  state.perception_mode = ipc::PerceptionMode::kLocalize;
  control_pub.publish_copy(state);
  usleep(300000);
  camera = test::spawn_process({HOMEWARD_CAMERA_BIN, "--source", kitti, "--frames", "1:29:2",
                                "--reverse", "--speed", "0.5"});
  const Seen returned = watch(sub, camera, 60 * kNsPerSecond);
  kill(perception, SIGTERM);
  EXPECT_EQ(test::wait_process(perception, 20 * kNsPerSecond), 0);
  EXPECT_GE(returned.snapshots, 12);
  EXPECT_EQ(returned.phase, ipc::Phase::kReturn);
  // The first frames' snapshots go out unlocalized while the localization thread searches the
  // route (no checkpoint: this map never had a return), then every one is localized.
  EXPECT_GE(returned.localized, returned.snapshots - 4) << "relocalized after the restart";
  std::filesystem::remove_all(map);
}

TEST_F(PerceptionProcess, LearnsAMapThenAfterARestartLocalizesTheWayBack) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  learn_restart_return(test::kitti_seq1_dir());
}

// The same on a sequence the bench's renderer writes here, so that a clone without the shared
// data tests the process's restart too.
TEST_F(PerceptionProcess, RenderedLearnsAMapThenAfterARestartLocalizesTheWayBack) {
  const std::string data =
      ::testing::TempDir() + "homeward_process_rendered_" + std::to_string(getpid());
  std::filesystem::remove_all(data);
  test::RenderedSequence(30, 0.6, 0.0175).write_kitti(data);
  learn_restart_return(data);
  std::filesystem::remove_all(data);
}

// A second homeward-perception on the same host is told that one runs, and by which pid, and
// exits 1; it used to reach iceoryx's error handler and abort (exit 134). The first one goes on.
TEST_F(PerceptionProcess, ASecondInstanceSaysAnotherRunsInsteadOfAborting) {
  const std::string map = ::testing::TempDir() + "homeward_second_" + std::to_string(getpid());
  ipc::Publisher<ipc::VehicleState> control_pub(ipc::topics::kVehicleState);
  const pid_t first = test::spawn_process({HOMEWARD_PERCEPTION_BIN, "--map", map + "-1"});
  ASSERT_GT(first, 0);
  ASSERT_TRUE(control_pub.wait_for_subscribers(20 * kNsPerSecond)) << "the first one is up";
  const pid_t second = test::spawn_process({HOMEWARD_PERCEPTION_BIN, "--map", map + "-2"});
  EXPECT_EQ(test::wait_process(second, 20 * kNsPerSecond), 1);
  EXPECT_EQ(waitpid(first, nullptr, WNOHANG), 0) << "the first one still runs";
  kill(first, SIGTERM);
  EXPECT_EQ(test::wait_process(first, 20 * kNsPerSecond), 0);
  std::filesystem::remove_all(map + "-1");
  std::filesystem::remove_all(map + "-2");
}

// A file where the map directory should be started without a word, and every write in flight
// then failed: refused at start, before connecting to anything (no RouDi needed to say so).
TEST(PerceptionStart, AMapPathThatIsAFileIsRefusedAtStart) {
  const std::string file = ::testing::TempDir() + "homeward-perception-map-file";
  std::ofstream(file) << "not a map\n";
  const pid_t pid = test::spawn_process({HOMEWARD_PERCEPTION_BIN, "--map", file});
  ASSERT_GT(pid, 0);
  EXPECT_EQ(test::wait_process(pid, 20 * kNsPerSecond), 2);
  std::filesystem::remove(file);
}

// One writer per map: a second homeward-perception on a map another process writes (this test
// holds its lock) is refused at start, before connecting, and writes nothing into it.
TEST(PerceptionStart, AMapAnotherProcessWritesIsRefusedAtStart) {
  const std::string map = ::testing::TempDir() + "homeward-perception-locked-map";
  std::filesystem::remove_all(map);
  {
    MapWriterLock held(map);
    const pid_t pid = test::spawn_process({HOMEWARD_PERCEPTION_BIN, "--map", map});
    ASSERT_GT(pid, 0);
    EXPECT_EQ(test::wait_process(pid, 20 * kNsPerSecond), 2);
  }
  EXPECT_FALSE(std::filesystem::exists(map)) << "the refused process made nothing there";
  std::filesystem::remove(MapWriterLock::lock_path(map));
}

}  // namespace
}  // namespace homeward::perception
