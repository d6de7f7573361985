#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <new>

#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/stereo_camera_msg.hpp"

namespace homeward {
namespace {

TEST(Messages, StereoFrameConstructorLeavesPixelsAlone) {
  // iceoryx constructs the loaned chunk with T's default constructor; zeroing 1.8 MB per frame
  // would cost about as much as the transport itself. Simulate a reused chunk.
  alignas(ipc::StereoFrame) static unsigned char storage[sizeof(ipc::StereoFrame)];
  std::memset(storage, 0xAB, sizeof(storage));
  auto* frame = new (storage) ipc::StereoFrame();
  EXPECT_EQ(frame->version, ipc::StereoFrame::kVersion);
  EXPECT_EQ(frame->width, 0);
  EXPECT_EQ(frame->sequence, 0u);
  EXPECT_EQ(frame->left[0], 0xAB);
  EXPECT_EQ(frame->right[ipc::StereoFrame::kMaxPixels - 1], 0xAB);
  frame->~StereoFrame();
}

TEST(Messages, StereoFrameHoldsA672x376Pair) {
  ipc::StereoFrame* frame = new ipc::StereoFrame();
  frame->width = 672;
  frame->height = 376;
  EXPECT_TRUE(frame->fits());
  EXPECT_EQ(frame->pixels() * 2u, 505344u);
  frame->width = 1281;
  EXPECT_FALSE(frame->fits());
  delete frame;
}

TEST(Messages, PoseRoundTripsThroughTheWire) {
  const Transform T = Transform::exp((Vector6d() << 1.0, -2.0, 3.0, 0.1, -0.4, 2.0).finished());
  const Transform back = ipc::from_msg(ipc::to_msg(T));
  EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-12);
  // The default pose is the identity.
  EXPECT_LT((ipc::from_msg(ipc::PoseMsg{}).matrix() - Eigen::Matrix4d::Identity()).norm(),
            0.0 + 1e-15);
}

// The stereo model crosses the process boundary whole: the frame's calibration carries the
// intrinsics and baseline, its own width and height the model's size.
TEST(Messages, TheStereoCameraRoundTripsThroughAFrame) {
  const StereoCamera camera{350.25, 349.75, 335.5, 187.125, 0.12, 672, 376};
  auto frame = std::make_unique<ipc::StereoFrame>();
  frame->width = 672;
  frame->height = 376;
  frame->calibration = ipc::to_msg(camera);
  const StereoCamera back = ipc::stereo_camera(*frame);
  EXPECT_EQ(back.fx, camera.fx);
  EXPECT_EQ(back.fy, camera.fy);
  EXPECT_EQ(back.cx, camera.cx);
  EXPECT_EQ(back.cy, camera.cy);
  EXPECT_EQ(back.baseline_m, camera.baseline_m);
  EXPECT_EQ(back.width, 672);
  EXPECT_EQ(back.height, 376);
}

TEST(Messages, EveryMessageStartsWithItsVersion) {
  EXPECT_EQ(ipc::LocalizationSnapshot{}.version, ipc::LocalizationSnapshot::kVersion);
  EXPECT_EQ(ipc::VehicleState{}.version, ipc::VehicleState::kVersion);
  EXPECT_EQ(ipc::OperatorCommand{}.version, ipc::OperatorCommand::kVersion);
  EXPECT_EQ(ipc::ControlStatus{}.version, ipc::ControlStatus::kVersion);
  EXPECT_LT(sizeof(ipc::LocalizationSnapshot), 16384u - 64u) << "must fit RouDi's 16 KiB pool";
}

// One notion, shared by control (its snapshot watchdog) and perception (map or localize):
// flying on vision is the return, the hover over home, and a HOLD that goes back to either; a
// HOLD in the learn phase is the autopilot's loiter under GPS.
TEST(Messages, FlyingOnVisionIsTheReturnsStatesAndAHoldThatResumesThem) {
  using S = ipc::ControlState;
  EXPECT_TRUE(ipc::flying_on_vision(S::kReturn, S::kReturn));
  EXPECT_TRUE(ipc::flying_on_vision(S::kHomeHover, S::kReturn));
  EXPECT_TRUE(ipc::flying_on_vision(S::kHold, S::kReturn));
  EXPECT_TRUE(ipc::flying_on_vision(S::kHold, S::kHomeHover));
  EXPECT_FALSE(ipc::flying_on_vision(S::kHold, S::kLearn));
  for (S s : {S::kIdle, S::kLearn, S::kManual}) {
    EXPECT_FALSE(ipc::flying_on_vision(s, S::kReturn)) << ipc::to_string(s);
  }
}

}  // namespace
}  // namespace homeward
