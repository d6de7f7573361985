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
  PerceptionCore core(config);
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
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace homeward::perception
