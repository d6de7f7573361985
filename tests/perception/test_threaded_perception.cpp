// PerceptionCore as homeward-perception runs it: the localization worker, the map loader and the
// windowed refinement on their own threads, and the map store's writer. A learn over a rendered
// flight, then the return over the same ground in reverse: what a user would see go wrong is a
// return that never localizes, or (under ./homeward tsan, which runs this suite) a race between
// the frame thread and the others.

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <memory>

#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/perception_core.hpp"
#include "rendered_sequence.hpp"

namespace homeward::perception {
namespace {

TEST(ThreadedPerception, LearnsThenLocalizesTheWayBackWithItsThreads) {
  const std::string dir = ::testing::TempDir() + "homeward_threaded_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  PerceptionConfig config;
  config.map_dir = dir + "/map";
  config.localization_thread = true;
  config.refine = true;
  test::RenderedSequence sequence(40, 0.6, 0.0);
  auto frame = std::make_unique<ipc::StereoFrame>();
  ipc::LocalizationSnapshot s;
  // The core's checkpoint writer renames its files until the core is gone: the map directory is
  // removed after it.
  auto core_owner = std::make_unique<PerceptionCore>(config);
  PerceptionCore& core = *core_owner;
  ipc::VehicleState state;
  core.on_vehicle_state(state);  // control up before the learn: a new route
  state.perception_mode = ipc::PerceptionMode::kMap;
  for (int k = 0; k < sequence.size(); ++k) {
    sequence.render(k, *frame);
    state.t_ns = frame->t_ns;
    core.on_vehicle_state(state);
    core.process(*frame, s);
  }
  EXPECT_GE(core.graph().vertex_count(), 5u);
  state.perception_mode = ipc::PerceptionMode::kLocalize;
  int attempts = 0, successes = 0;
  for (int k = sequence.size() - 1; k >= 0; k -= 2) {
    sequence.render(k, *frame);
    frame->t_ns = static_cast<int64_t>(2 * sequence.size() - k) * 100'000'000;
    state.t_ns = frame->t_ns;
    core.on_vehicle_state(state);
    core.process(*frame, s);
    attempts += s.localization_attempt != 0 ? 1 : 0;
    successes += s.localization_attempt == 1 ? 1 : 0;
    usleep(20000);  // the camera's period: the worker's results arrive frames late, as they do
  }
  EXPECT_EQ(core.phase(), ipc::Phase::kReturn);
  // How many results arrive depends on the machine's speed (the worker runs beside the frames);
  // that they localize does not.
  EXPECT_GE(successes, 1) << "the return localized against the map its threads built";
  EXPECT_GE(2 * successes, attempts) << successes << " of " << attempts << " localizations";
  core_owner.reset();
  std::filesystem::remove_all(dir);
}

// A return handed over at cruise speed must be flown, braked first, from its first frame: the
// route's last vertex is where VO's keyframe is, so the first return snapshot is placed there
// (dead-reckoned, not localized) before the first localization's result arrives. Before, control
// had no path for the placement search's 0.2 s and flew level on, over a metre past the map.
TEST(ThreadedPerception, TheReturnStartsAtTheLearnsLastVertexBeforeAnyLocalization) {
  const std::string dir = ::testing::TempDir() + "homeward_start_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  PerceptionConfig config;
  config.map_dir = dir + "/map";
  config.localization_thread = true;
  config.result_latency_frames = 3;
  config.refine = false;
  test::RenderedSequence sequence(20, 0.6, 0.0);
  auto frame = std::make_unique<ipc::StereoFrame>();
  ipc::LocalizationSnapshot s;
  // The core's checkpoint writer renames its files until the core is gone: the map directory is
  // removed after it.
  auto core_owner = std::make_unique<PerceptionCore>(config);
  PerceptionCore& core = *core_owner;
  ipc::VehicleState state;
  core.on_vehicle_state(state);
  state.perception_mode = ipc::PerceptionMode::kMap;
  int k = 0;
  for (; k < sequence.size(); ++k) {
    sequence.render(k, *frame);
    state.t_ns = frame->t_ns;
    core.on_vehicle_state(state);
    core.process(*frame, s);
  }
  const ipc::LocalizationSnapshot learned = s;
  ASSERT_EQ(learned.trunk_vertex_id, core.graph().vertices().rbegin()->first);
  state.perception_mode = ipc::PerceptionMode::kLocalize;
  sequence.render(sequence.size() - 1, *frame);  // the learn's last view, a frame later
  frame->t_ns = static_cast<int64_t>(k + 1) * 100'000'000;
  state.t_ns = frame->t_ns;
  core.on_vehicle_state(state);
  core.process(*frame, s);
  EXPECT_EQ(s.phase, ipc::Phase::kReturn);
  EXPECT_EQ(s.placed, 1) << "no path for control until a localization arrives";
  EXPECT_EQ(s.localized, 0) << "dead-reckoned: the watchdog must still count";
  EXPECT_EQ(s.trunk_vertex_id, learned.trunk_vertex_id);
  const Transform T_return_learned =
      ipc::from_msg(s.T_leaf_trunk) * ipc::from_msg(learned.T_leaf_trunk).inverse();
  EXPECT_LT(T_return_learned.translation_norm(), 0.05) << "the same view: VO's same pose";
  for (int back = sequence.size() - 2; back >= 0 && s.localized == 0; --back) {
    sequence.render(back, *frame);  // the way back
    frame->t_ns = static_cast<int64_t>(2 * sequence.size() - back) * 100'000'000;
    state.t_ns = frame->t_ns;
    core.on_vehicle_state(state);
    core.process(*frame, s);
  }
  EXPECT_EQ(s.localized, 1) << "the first keyframe's localization tracks from the start ("
                            << s.localization_inliers << " inliers, attempt "
                            << int(s.localization_attempt) << ")";
  core_owner.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace homeward::perception
