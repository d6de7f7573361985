// Perception end to end on stereo sequences the bench's own renderer draws at test time, so
// that a clone without the shared KITTI data still tests VO against a ground truth known
// exactly: a drift bound over a straight and a turning flight over the village.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "homeward/hil/stereo_renderer.hpp"
#include "homeward/hil/world.hpp"
#include "homeward/perception/trajectory_eval.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {
namespace {

// The camera 12 m up, looking along the heading and 60 degrees down (the bench's gimbal at
// learn), in the optical frame (x right, y down, z forward) of an ENU world.
Transform camera_pose(const Eigen::Vector2d& p, double heading) {
  const double pitch = 1.05;
  const Eigen::Vector3d forward(std::cos(heading) * std::cos(pitch),
                                std::sin(heading) * std::cos(pitch), -std::sin(pitch));
  const Eigen::Vector3d right(std::sin(heading), -std::cos(heading), 0.0);
  Eigen::Matrix3d C_world_sensor;
  C_world_sensor.col(0) = right;
  C_world_sensor.col(1) = forward.cross(right);
  C_world_sensor.col(2) = forward;
  return Transform(C_world_sensor, Eigen::Vector3d(p.x(), p.y(), 12.0));
}

struct RenderedRun {
  DriftStats drift;
  int frames = 0;
  int failures = 0;
};

// Flies the camera along an arc of the given turn rate at 3 m/s, rendered at 15 Hz, through VO.
RenderedRun fly(double turn_rate_rad_s, int frames, const VoConfig& config = VoConfig{}) {
  const double speed = 3.0, dt = 1.0 / 15.0;
  std::vector<Eigen::Vector2d> path;
  std::vector<double> heading;
  Eigen::Vector2d p(0.0, 0.0);
  double psi = 0.0;
  for (int k = 0; k < frames; ++k) {
    path.push_back(p);
    heading.push_back(psi);
    p += speed * dt * Eigen::Vector2d(std::cos(psi), std::sin(psi));
    psi += turn_rate_rad_s * dt;
  }
  const hil::World world(hil::WorldConfig{}, 21, path);
  hil::CameraConfig camera;
  hil::StereoRenderer renderer(world, camera, 5);
  VisualOdometry vo{config};
  auto frame = std::make_unique<ipc::StereoFrame>();
  frame->width = static_cast<uint16_t>(camera.width);
  frame->height = static_cast<uint16_t>(camera.height);
  frame->calibration = {camera.fx, camera.fy, camera.principal_x(), camera.principal_y(),
                        camera.baseline_m};
  std::vector<Transform> estimate, truth;
  Transform T_first_keyframe;
  const Transform T_first_world = camera_pose(path[0], heading[0]).inverse();
  RenderedRun run;
  for (int k = 0; k < frames; ++k) {
    const Transform T_world_sensor = camera_pose(path[k], heading[k]);
    renderer.render_pair(T_world_sensor, T_world_sensor, dt, frame->left, frame->right);
    frame->t_ns = static_cast<int64_t>(k * dt * 1e9);
    const VoResult r = vo.process(*frame);
    const Transform T_first_frame = T_first_keyframe * r.T_frame_keyframe.inverse();
    if (r.new_keyframe) {
      T_first_keyframe = T_first_frame;
    }
    run.failures += r.ok ? 0 : 1;
    estimate.push_back(T_first_frame);
    truth.push_back(T_first_world * T_world_sensor);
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

}  // namespace
}  // namespace homeward::perception
