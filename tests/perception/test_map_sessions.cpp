// Map sessions that survive restarts, on the shared KITTI frames through PerceptionCore (the
// code homeward-perception runs): a perception restarted in the middle of the route goes on
// with the map on disk (ids never repeat, the new session joined to the last vertex), and a
// new route never deletes the map of an earlier one.

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <set>

#include "../drivers/shared_data.hpp"
#include "homeward/camera/frame_from_source.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/perception_core.hpp"
#include "homeward/perception/trajectory_eval.hpp"

namespace homeward::perception {
namespace {

namespace fs = std::filesystem;

class MapSessions : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::have_kitti_seq1()) {
      GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
    }
    truth_ = read_kitti_poses(test::kitti_seq1_dir() + "/poses.txt");
    dir_ = ::testing::TempDir() + "homeward_sessions_" + std::to_string(getpid());
    fs::remove_all(dir_);
    fs::remove_all(dir_ + "-parent");
  }
  void TearDown() override { fs::remove_all(dir_ + "-parent"); }

  // Frames [first, last) through a core, with the vehicle's GPS-aided navigation from the
  // ground truth (the camera is the vehicle here: T_sensor_vehicle is the identity).
  void fly(PerceptionCore& core, std::size_t first, std::size_t last) {
    drivers::SourceOptions options;
    options.frames.first = first;
    options.frames.last = last;
    drivers::KittiSource source(test::kitti_seq1_dir(), options);
    auto frame = std::make_unique<ipc::StereoFrame>();
    ipc::LocalizationSnapshot s;
    for (std::size_t i = first; camera::read_frame(source, *frame); ++i) {
      ipc::VehicleState state;
      state.control_state = ipc::ControlState::kLearn;
      state.position_valid = true;
      state.T_local_vehicle = ipc::to_msg(truth_[i]);
      core.on_vehicle_state(state);
      core.process(*frame, s);
    }
  }

  PerceptionConfig config() const {
    PerceptionConfig c;
    c.map_dir = dir_ + "-parent/map";
    c.localization_thread = false;
    return c;
  }

  std::vector<Transform> truth_;
  std::string dir_;
};

TEST_F(MapSessions, ARestartMidLearnGoesOnWithTheMapOnDiskJoinedToItsLastVertex) {
  std::size_t first_session = 0;
  {
    PerceptionCore core(config());
    ipc::VehicleState idle;  // the process was up before the learn began
    core.on_vehicle_state(idle);
    fly(core, 0, 20);
    first_session = core.graph().vertex_count();
  }  // killed: nothing is flushed at exit that was not already durable
  PerceptionCore restarted(config());
  fly(restarted, 23, 40);  // the first state it hears is LEARN: a restart mid-route
  PoseGraph graph;
  const auto report = MapStore::load(config().map_dir, graph, false);
  EXPECT_TRUE(report.problems.empty());
  EXPECT_EQ(report.segments, 2u);
  EXPECT_EQ(graph.vertex_count(), first_session + 17) << "a vertex id was reused";
  // One unbroken privileged chain from the first vertex to the last.
  uint64_t id = graph.vertices().begin()->first;
  std::size_t walked = 1;
  while (auto next = graph.next_privileged(id)) {
    id = *next;
    ++walked;
  }
  EXPECT_EQ(walked, graph.vertex_count());
  // The chain's span matches the ground truth from frame 0 to frame 39.
  const Transform T_first_last = *graph.chain_transform(graph.vertices().begin()->first, id);
  const double truth = (truth_[39].r() - truth_[0].r()).norm();
  EXPECT_NEAR((T_first_last.inverse().r()).norm(), truth, 0.02 * truth);
}

// The operator's return on the pad, before any learn: nothing on disk to localize against, so
// perception stays idle (control denies that return), and the learn that follows maps.
TEST_F(MapSessions, AReturnWithNoMapOnDiskLeavesPerceptionIdleForTheLearn) {
  PerceptionCore core(config());
  core.on_command(ipc::CommandType::kReturn);
  EXPECT_EQ(core.phase(), ipc::Phase::kIdle);
  core.on_command(ipc::CommandType::kLearn);
  EXPECT_EQ(core.phase(), ipc::Phase::kLearn);
}

TEST_F(MapSessions, ANewRouteKeepsTheEarlierMapAside) {
  {
    PerceptionCore core(config());
    core.on_command(ipc::CommandType::kLearn);
    fly(core, 0, 6);
  }
  PerceptionCore next(config());
  ipc::VehicleState idle;
  next.on_vehicle_state(idle);
  fly(next, 10, 16);
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_ + "-parent")) {
    names.insert(e.path().filename().string());
  }
  ASSERT_EQ(names.size(), 2u);
  PoseGraph earlier, now;
  MapStore::load(dir_ + "-parent/" + *std::next(names.begin()), earlier, false);
  MapStore::load(config().map_dir, now, false);
  EXPECT_EQ(earlier.vertex_count(), 6u);
  EXPECT_EQ(now.vertex_count(), 6u);
}

}  // namespace
}  // namespace homeward::perception
