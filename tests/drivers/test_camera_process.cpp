// homeward-camera as a process: a dataset's frames arrive through RouDi, in order, whole.

#include <gtest/gtest.h>

#include "../ipc/roudi_fixture.hpp"
#include "../tool_run.hpp"
#include "homeward/ipc/subscriber.hpp"
#include "shared_data.hpp"

namespace homeward {
namespace {

class CameraProcess : public test::RoudiTest {};

TEST_F(CameraProcess, PublishesTheDatasetFramesInOrder) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  ipc::Subscriber<ipc::StereoFrame> sub(ipc::topics::kStereoFrame,
                                        ipc::SubscriberOptions{.queue_capacity = 16});
  const pid_t camera =
      test::spawn_process({HOMEWARD_CAMERA_BIN, "--source", "kitti:" + test::kitti_seq1_dir(),
                           "--frames", "0:12", "--resize", "672x376", "--speed", "4"});
  ASSERT_GT(camera, 0);
  uint64_t expected = 0;
  int64_t last_t = 0;
  bool monotonic = true;
  const int64_t deadline = monotonic_now_ns() + 20 * kNsPerSecond;
  while (expected < 12 && monotonic_now_ns() < deadline) {
    const bool got = sub.take([&](const ipc::StereoFrame& f) {
      EXPECT_EQ(f.sequence, expected);
      EXPECT_EQ(f.width, 672);
      EXPECT_EQ(f.height, 376);
      monotonic = monotonic && f.t_ns > last_t;
      last_t = f.t_ns;
      ++expected;
    });
    if (!got) {
      usleep(2000);
    }
  }
  EXPECT_EQ(expected, 12u);
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(test::wait_process(camera, 20 * kNsPerSecond), 0);
}

// A bad source was answered "RouDi is not running" when RouDi was not there: the source is
// opened before connecting, so what is wrong with it is what is said (no RouDi needed).
TEST(CameraStart, ABadSourceIsSaidBeforeConnecting) {
  for (const std::string source : {"kitti:/nonexistent-dataset", "nosuch:thing"}) {
    const test::ToolRun r =
        test::run_tool(std::string(HOMEWARD_CAMERA_BIN) + " --source " + source);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find(source.substr(source.find(':') + 1)), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("RouDi"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace homeward
