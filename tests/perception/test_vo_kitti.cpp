// Visual odometry on real KITTI frames (../shared/data/kitti_odometry_seq1, 51 frames, about
// 60 m) against ground truth, with the default configuration. The bounds are what this VO
// measured here (0.97% end-point drift, ATE RMSE 0.35 m; libviso2: 1.06%, 0.39 m) with a
// margin, so that a regression fails the test and noise does not.

#include <gtest/gtest.h>

#include <memory>

#include "../drivers/shared_data.hpp"
#include "homeward/camera/frame_from_source.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/perception/trajectory_eval.hpp"
#include "homeward/perception/visual_odometry.hpp"

namespace homeward::perception {
namespace {

TEST(VoKitti, DriftOnTheSharedSequenceStaysWithinItsBound) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  drivers::KittiSource source(test::kitti_seq1_dir(), {});
  VisualOdometry vo{VoConfig{}};
  auto frame = std::make_unique<ipc::StereoFrame>();
  std::vector<Transform> estimate;
  Transform T_first_keyframe;
  int failures = 0;
  while (camera::read_frame(source, *frame)) {
    const auto r = vo.process(*frame);
    const Transform T_first_frame = T_first_keyframe * r.T_frame_keyframe.inverse();
    if (r.new_keyframe) {
      T_first_keyframe = T_first_frame;
    }
    failures += r.ok ? 0 : 1;
    estimate.push_back(T_first_frame);
  }
  const auto truth = read_kitti_poses(test::kitti_seq1_dir() + "/poses.txt");
  const auto d = drift(estimate, truth);
  EXPECT_GT(d.path_length_m, 55.0);
  EXPECT_LT(d.end_drift_percent, 1.2);
  EXPECT_LT(d.ate_rmse_m, 0.45);
  EXPECT_LE(failures, 2);
  std::printf("VO on kitti_odometry_seq1: end-point drift %.2f%%, ATE RMSE %.3f m, %d failures\n",
              d.end_drift_percent, d.ate_rmse_m, failures);
}

}  // namespace
}  // namespace homeward::perception
