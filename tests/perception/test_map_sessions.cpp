// Map sessions that survive restarts, on the shared KITTI frames through PerceptionCore (the
// code homeward-perception runs): a perception restarted in the middle of the route goes on
// with the map on disk (ids never repeat, the new session joined to the last vertex), and a
// new route never deletes the map of an earlier one.

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <set>
#include <vector>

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
  // The last frame's snapshot.
  ipc::LocalizationSnapshot fly(PerceptionCore& core, std::size_t first, std::size_t last,
                                ipc::PerceptionMode mode = ipc::PerceptionMode::kMap) {
    drivers::SourceOptions options;
    options.frames.first = first;
    options.frames.last = last;
    drivers::KittiSource source(test::kitti_seq1_dir(), options);
    auto frame = std::make_unique<ipc::StereoFrame>();
    ipc::LocalizationSnapshot s;
    for (std::size_t i = first; camera::read_frame(source, *frame); ++i) {
      ipc::VehicleState state;
      state.control_state = mode == ipc::PerceptionMode::kMap ? ipc::ControlState::kLearn
                                                              : ipc::ControlState::kReturn;
      state.perception_mode = mode;
      state.position_valid = true;
      state.T_local_vehicle = ipc::to_msg(truth_[i]);
      core.on_vehicle_state(state);
      core.process(*frame, s);
    }
    return s;
  }

  // The vertex counts of the maps beside each other: the earlier one moved aside, then map_dir
  // (the maps' writer lock, .map.lock, is beside them too).
  std::vector<std::size_t> stored_maps() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_ + "-parent")) {
      if (e.is_directory()) {
        names.insert(e.path().filename().string());
      }
    }
    std::vector<std::size_t> counts;
    for (auto it = names.rbegin(); it != names.rend(); ++it) {
      PoseGraph g;
      MapStore::load(dir_ + "-parent/" + *it, g, false);
      counts.push_back(g.vertex_count());
    }
    return counts;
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
  fly(restarted, 23, 40);  // the first state it hears says map: a restart mid-route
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

// A restarted process has no map in memory until control decides to return; its snapshots say
// whether one is stored, so that control can grant a return from IDLE with a map on disk and
// deny one on the pad before any learn.
TEST_F(MapSessions, SnapshotsSayWhetherAMapIsStoredBeforeAnyIsLoaded) {
  auto frame = std::make_unique<ipc::StereoFrame>();
  ipc::LocalizationSnapshot s;
  {
    PerceptionCore core(config());
    drivers::KittiSource source(test::kitti_seq1_dir(), drivers::SourceOptions{});
    ASSERT_TRUE(camera::read_frame(source, *frame));
    core.process(*frame, s);
    EXPECT_EQ(s.map_vertex_count, 0u);
    EXPECT_EQ(s.map_on_disk, 0) << "no map was ever learned here";
    fly(core, 0, 6);
  }
  PerceptionCore restarted(config());
  restarted.on_vehicle_state(ipc::VehicleState{});  // control just started: idle
  restarted.process(*frame, s);
  EXPECT_EQ(restarted.phase(), ipc::Phase::kIdle);
  EXPECT_EQ(s.map_vertex_count, 0u);
  EXPECT_EQ(s.map_on_disk, 1) << "the learned map is on disk";
}

// Return and then learn again: the second route is a map of its own, the first kept aside
// whole (a return that control granted ends that route's map; a new learn does not append to
// it, nor lose it).
TEST_F(MapSessions, ALearnAfterAReturnBuildsItsOwnMap) {
  PerceptionCore core(config());
  core.on_vehicle_state(ipc::VehicleState{});
  fly(core, 0, 8);
  const std::size_t first_route = core.graph().vertex_count();
  fly(core, 8, 12, ipc::PerceptionMode::kLocalize);
  EXPECT_EQ(core.phase(), ipc::Phase::kReturn);
  fly(core, 14, 20);
  EXPECT_EQ(core.phase(), ipc::Phase::kLearn);
  EXPECT_EQ(core.graph().vertex_count(), 6u) << "the new route's map starts empty";
  EXPECT_EQ(stored_maps(), (std::vector<std::size_t>{first_route, 6u}));
}

TEST_F(MapSessions, ANewRouteKeepsTheEarlierMapAside) {
  {
    PerceptionCore core(config());
    core.set_mode(ipc::PerceptionMode::kMap);
    fly(core, 0, 6);
  }
  PerceptionCore next(config());
  ipc::VehicleState idle;
  next.on_vehicle_state(idle);
  fly(next, 10, 16);
  EXPECT_EQ(stored_maps(), (std::vector<std::size_t>{6u, 6u}));
}

// One writer per map: a second perception on the same map_dir (a second process started by
// mistake) neither moves the first's map aside nor writes into it; its records are counted as
// storage failures and the first's map loads whole.
TEST_F(MapSessions, ASecondWriterOfTheSameMapWritesNothingOfIt) {
  PerceptionCore first(config());
  first.set_mode(ipc::PerceptionMode::kMap);
  fly(first, 0, 6);
  {
    PerceptionCore second(config());
    EXPECT_THROW(second.claim_map(), MapLockError);
    second.set_mode(ipc::PerceptionMode::kMap);
    const ipc::LocalizationSnapshot s = fly(second, 10, 16);
    EXPECT_GT(second.storage_failures(), 0u);
    EXPECT_EQ(s.map_storage_failed, 1) << "said to control";
    EXPECT_GT(s.map_vertex_count, 0u);
    EXPECT_EQ(s.map_vertices_durable, 0u) << "nothing of its map is on the disk";
  }
  const ipc::LocalizationSnapshot s = fly(first, 6, 8);
  EXPECT_EQ(s.map_storage_failed, 0);
  EXPECT_LE(s.map_vertices_durable, s.map_vertex_count);
  EXPECT_EQ(stored_maps(), (std::vector<std::size_t>{first.graph().vertex_count()}))
      << "one map, the first's, nothing moved aside";
}

}  // namespace
}  // namespace homeward::perception
