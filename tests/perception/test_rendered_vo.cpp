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

// The means measured (mean_over_villages; the same with VO's prior perturbed by 1e-12).
constexpr double kStraightDriftPercent = 1.69, kStraightAteM = 0.269;
constexpr double kTurningDriftPercent = 1.65, kTurningAteM = 0.273;

struct RenderedRun {
  DriftStats drift;
  int frames = 0;
  int failures = 0;
};

// Flies the camera along an arc of the given turn rate at 3 m/s, rendered at 15 Hz, through VO,
// over the village of the given seed.
RenderedRun fly(double turn_rate_rad_s, int frames, uint32_t seed = 21) {
  const double dt = 1.0 / 15.0;
  test::RenderedSequence sequence(frames, 3.0 * dt, turn_rate_rad_s * dt, seed);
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
      "rendered flight, village %u, turn %.2f rad/s: path %.1f m, end error %.3f m (%.2f%%), "
      "ATE %.3f m, %d of %d frames dead-reckoned\n",
      seed, turn_rate_rad_s, run.drift.path_length_m, run.drift.end_error_m,
      run.drift.end_drift_percent, run.drift.ate_rmse_m, run.failures, frames);
  return run;
}

// From 12 m up, 60 degrees down, the ground lies 14-30 m away: 1.4-3 pixels of disparity over
// the bench camera's 0.12 m baseline, so depth is weak and the drift is higher than on KITTI's
// 0.54 m. One flight's figure is chaotic: a 1e-12 change to VO's motion prior moved the
// straight flight's drift from 1.46% to 1.27% and the turning one's from 1.18% to 1.82% (the
// matching and MLESAC decisions at their thresholds flip, and everything after follows). So the
// bounds hold the mean over three villages, at the figure measured plus 10% (drift and ATE):
// a regression moves the mean, a rounding does not.
struct Mean {
  double drift_percent = 0.0, ate_m = 0.0;
  int failures = 0;
};
Mean mean_over_villages(double turn_rate_rad_s) {
  Mean m;
  const uint32_t seeds[] = {21, 22, 23};
  for (uint32_t seed : seeds) {
    const RenderedRun run = fly(turn_rate_rad_s, 150, seed);  // 30 m
    m.drift_percent += run.drift.end_drift_percent / 3.0;
    m.ate_m += run.drift.ate_rmse_m / 3.0;
    m.failures += run.failures;
  }
  std::printf("mean over 3 villages, turn %.2f rad/s: drift %.2f%%, ATE %.3f m\n", turn_rate_rad_s,
              m.drift_percent, m.ate_m);
  return m;
}

TEST(RenderedVo, AStraightFlightOverTheVillageDriftsWithinItsMeasuredBound) {
  const Mean m = mean_over_villages(0.0);
  EXPECT_EQ(m.failures, 0);
  EXPECT_LT(m.drift_percent, kStraightDriftPercent * 1.1);
  EXPECT_LT(m.ate_m, kStraightAteM * 1.1);
}

TEST(RenderedVo, ATurningFlightDriftsWithinItsMeasuredBound) {
  const Mean m = mean_over_villages(0.1);  // 86 degrees of turn
  EXPECT_EQ(m.failures, 0);
  EXPECT_LT(m.drift_percent, kTurningDriftPercent * 1.1);
  EXPECT_LT(m.ate_m, kTurningAteM * 1.1);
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
