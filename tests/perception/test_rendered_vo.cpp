// Perception end to end on stereo sequences the bench's own renderer draws at test time, so
// that a clone without the shared KITTI data still tests VO against a ground truth known
// exactly: a drift bound over a straight and a turning flight over the village.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "homeward/perception/trajectory_eval.hpp"
#include "homeward/perception/visual_odometry.hpp"
#include "rendered_sequence.hpp"

namespace homeward::perception {
namespace {

struct RenderedRun {
  DriftStats drift;
  int frames = 0;
  int failures = 0;
};

// Flies the camera along an arc of the given turn rate at 3 m/s, rendered at 15 Hz, through VO.
RenderedRun fly(double turn_rate_rad_s, int frames) {
  const double dt = 1.0 / 15.0;
  test::RenderedSequence sequence(frames, 3.0 * dt, turn_rate_rad_s * dt);
  VisualOdometry vo{VoConfig{}};
  auto frame = std::make_unique<ipc::StereoFrame>();
  std::vector<Transform> estimate, truth;
  Transform T_first_keyframe;
  const Transform T_first_world = sequence.T_world_sensor(0).inverse();
  RenderedRun run;
  for (int k = 0; k < frames; ++k) {
    sequence.render(k, *frame);
    const VoResult r = vo.process(*frame);
    const Transform T_first_frame = T_first_keyframe * r.T_frame_keyframe.inverse();
    if (r.new_keyframe) {
      T_first_keyframe = T_first_frame;
    }
    run.failures += r.ok ? 0 : 1;
    estimate.push_back(T_first_frame);
    truth.push_back(T_first_world * sequence.T_world_sensor(k));
  }
  run.frames = frames;
  run.drift = drift(estimate, truth);
  std::printf(
      "rendered flight, turn %.2f rad/s: path %.1f m, end error %.3f m (%.2f%%), ATE %.3f m, "
      "%d of %d frames dead-reckoned\n",
      turn_rate_rad_s, run.drift.path_length_m, run.drift.end_error_m, run.drift.end_drift_percent,
      run.drift.ate_rmse_m, run.failures, frames);
  return run;
}

// From 12 m up, 60 degrees down, the ground lies 14-30 m away: 1.4-3 pixels of disparity over
// the bench camera's 0.12 m baseline, so depth is weak and the drift is higher than on KITTI's
// 0.54 m (1.46% and 1.18% today; stereo by descriptor matching gave 2.25% on the straight).
// The renderer and VO are seeded: the figures repeat exactly, and the bounds catch a
// regression, not noise.
TEST(RenderedVo, AStraightFlightOverTheVillageDriftsUnderTwoPercent) {
  const RenderedRun run = fly(0.0, 150);  // 30 m
  EXPECT_EQ(run.failures, 0);
  EXPECT_LT(run.drift.end_drift_percent, 2.0);
}

TEST(RenderedVo, ATurningFlightDriftsUnderTwoPercent) {
  const RenderedRun run = fly(0.1, 150);  // 30 m, 86 degrees of turn
  EXPECT_EQ(run.failures, 0);
  EXPECT_LT(run.drift.end_drift_percent, 2.0);
}

// A camera that drops out for a second (a USB reset, a stalled driver): the motion prior of the
// first frame after it is a second's motion on, not one frame's, so the guided search looks
// where the features are. At 5 m/s a one-frame prior would be 4.5 m short.
TEST(RenderedVo, TheMotionPriorAfterASecondsDropIsASecondsMotion) {
  test::RenderedSequence sequence(31, 0.5, 0.0);  // 5 m/s at the renderer's 10 Hz
  VisualOdometry vo{VoConfig{}};
  auto frame = std::make_unique<ipc::StereoFrame>();
  int keyframe_index = 0;
  for (int k = 0; k < 20; ++k) {
    sequence.render(k, *frame);
    const VoResult r = vo.process(*frame);
    ASSERT_TRUE(r.ok) << "frame " << k;
    keyframe_index = r.new_keyframe ? k : keyframe_index;
  }
  for (int k = 20; k < 30; ++k) {
    sequence.render(k, *frame);  // rendered (the exposure model runs on) but never delivered
  }
  sequence.render(30, *frame);
  const Transform T_frame_keyframe_truth =
      sequence.T_world_sensor(30).inverse() * sequence.T_world_sensor(keyframe_index);
  const Transform prior = vo.prior_at(frame->t_ns);
  const double prior_error_m = (prior.r() - T_frame_keyframe_truth.r()).norm();
  std::printf("prior after a 1 s drop: %.2f m from the truth (%.1f m travelled)\n", prior_error_m,
              (sequence.T_world_sensor(30).r() - sequence.T_world_sensor(19).r()).norm());
  EXPECT_LT(prior_error_m, 0.5);
  const VoResult r = vo.process(*frame);
  EXPECT_TRUE(r.ok);
  EXPECT_LT((r.T_frame_keyframe.r() - T_frame_keyframe_truth.r()).norm(), 0.3);
}

}  // namespace
}  // namespace homeward::perception
