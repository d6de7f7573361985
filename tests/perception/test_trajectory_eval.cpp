// The trajectory figures the tools print: Horn's alignment recovers any rigid motion between
// an estimate and its truth (property), the ATE it leaves is the estimate's own error, and
// EuRoC's ground truth is read and looked up by time as distributed.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "homeward/perception/trajectory_eval.hpp"

namespace homeward::perception {
namespace {

std::vector<Transform> wiggly_path(std::mt19937& rng, int n) {
  std::normal_distribution<double> step(0.0, 0.05);
  std::vector<Transform> path;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    p += Eigen::Vector3d(0.03 + step(rng), step(rng), step(rng));
    path.emplace_back(Eigen::Matrix3d::Identity(), p);
  }
  return path;
}

TEST(AlignedDrift, AnyRigidMotionOfAnExactEstimateAlignsToZeroError) {
  std::mt19937 rng(7);
  std::normal_distribution<double> any(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const auto truth = wiggly_path(rng, 60);
    const Transform T_est_gt = Transform::exp(
        (Vector6d() << 3 * any(rng), 3 * any(rng), any(rng), any(rng), any(rng), any(rng))
            .finished());
    std::vector<Transform> estimate;
    for (const auto& T : truth) {
      estimate.push_back(T_est_gt * T);
    }
    const DriftStats d = aligned_drift(estimate, truth);
    EXPECT_LT(d.ate_rmse_m, 1e-9) << "trial " << trial;
    EXPECT_LT(d.end_error_m, 1e-9);
    EXPECT_GT(drift(estimate, truth).ate_rmse_m, 0.1) << "unaligned, the motion shows";
  }
}

TEST(AlignedDrift, TheAteLeftIsTheEstimatesOwnNoiseAndNeverMoreThanUnaligned) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  const auto truth = wiggly_path(rng, 200);
  std::vector<Transform> estimate;
  for (const auto& T : truth) {
    estimate.emplace_back(T.C(), T.r() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  const DriftStats aligned = aligned_drift(estimate, truth);
  EXPECT_NEAR(aligned.ate_rmse_m, 0.01 * std::sqrt(3.0), 0.003);
  EXPECT_LE(aligned.ate_rmse_m, drift(estimate, truth).ate_rmse_m + 1e-12)
      << "the alignment minimises the squared error";
}

TEST(EurocGroundTruth, IsReadAsDistributedAndLookedUpByTime) {
  const std::string path = ::testing::TempDir() + "homeward_euroc_gt.csv";
  std::ofstream(path) << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], "
                         "q_RS_x [], q_RS_y [], q_RS_z []\r\n"
                         "1000000000,1.0,2.0,3.0,1,0,0,0\r\n"
                         "1005000000,1.5,2.0,3.0,0.7071068,0,0,0.7071068\r\n";
  const auto rows = read_euroc_ground_truth(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NEAR(rows[1].second.r().x(), 1.5, 1e-12);
  const auto near = ground_truth_at(rows, 1'004'990'000, 100'000);
  ASSERT_TRUE(near);
  EXPECT_NEAR(near->r().x(), 1.5, 1e-12) << "the nearer row";
  EXPECT_FALSE(ground_truth_at(rows, 1'002'500'000, 100'000)) << "none within the tolerance";
  EXPECT_FALSE(ground_truth_at(rows, 2'000'000'000, 100'000));
  std::ofstream(path) << "1000000000,1.0,2.0,nan,1,0,0,0\n";
  EXPECT_THROW(read_euroc_ground_truth(path), std::runtime_error);
  std::ofstream(path) << "1000000000,1.0,2.0,3.0,2,0,0,0\n";
  EXPECT_THROW(read_euroc_ground_truth(path), std::runtime_error) << "not a unit quaternion";
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace homeward::perception
