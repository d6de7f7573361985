// The return phase on real data, through the real executable: learn on the even frames of the
// shared KITTI sequence, then localize the odd frames played in reverse against that map. At
// least 95% of the frames must be localized, and the leaf's position relative to its trunk must
// be within 0.3 m of the ground truth's relative position.
//
// The same with localization in its own thread and the frames at the camera's 10 Hz, as in the
// perception process: results arrive frames after their keyframes and are carried over by VO.
// The frames before the first placement (a search of the whole route, seconds on a long one)
// are published unlocalized, so there every frame from the first localized one on must be.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../drivers/shared_data.hpp"
#include "../tool_run.hpp"
#include "homeward/drivers/camera/euroc_source.hpp"
#include "homeward/perception/trajectory_eval.hpp"
#include "rendered_sequence.hpp"

// After Eigen (OpenCV's bridge needs it declared first).
#include <opencv2/core/eigen.hpp>

namespace homeward::perception {
namespace {

// Learns the even frames of a KITTI-layout sequence and localizes the odd ones in reverse;
// checks the localization rate and the leaf-to-trunk error against the sequence's poses.txt.
void fly_return(const std::string& data, const std::string& name, bool threaded) {
  const std::string tmp = ::testing::TempDir() + "homeward_return_" + std::to_string(getpid());
  std::filesystem::remove_all(tmp);
  std::filesystem::create_directories(tmp);
  const std::string bin = HOMEWARD_REPLAY_BIN;
  ASSERT_EQ(std::system((bin + " learn --dataset kitti:" + data + " --frames 0:51:2 --trajectory " +
                         tmp + "/learn.tum --map " + tmp + "/map > " + tmp + "/learn.log 2>&1")
                            .c_str()),
            0);
  ASSERT_EQ(std::system((bin + " return --dataset kitti:" + data + " --map " + tmp +
                         "/map --frames 1:51:2 --reverse --out " + tmp + "/loc.csv" +
                         (threaded ? " --threaded 10" : "") + " > " + tmp + "/return.log 2>&1")
                            .c_str()),
            0);
  const auto truth = read_kitti_poses(data + "/poses.txt");
  std::ifstream csv(tmp + "/loc.csv");
  std::string line;
  std::getline(csv, line);  // header
  int rows = 0;
  int localized = 0;
  int first_localized = -1;
  int within = 0;
  double worst = 0.0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) {
      v.push_back(std::stod(cell));
    }
    ASSERT_EQ(v.size(), 19u) << line;
    ++rows;
    if (v[1] < 0.5) {
      continue;
    }
    if (first_localized < 0) {
      first_localized = rows - 1;
    }
    ++localized;
    const auto leaf = static_cast<std::size_t>(std::lround(v[0] / 1e8));
    const auto trunk = static_cast<std::size_t>(std::lround(v[3] / 1e8));
    const Eigen::Vector3d gt = (truth[leaf].inverse() * truth[trunk]).r();
    const double e = (Eigen::Vector3d(v[4], v[5], v[6]) - gt).norm();
    worst = std::max(worst, e);
    within += e <= 0.3;
  }
  EXPECT_EQ(rows, 25);
  if (threaded) {
    ASSERT_GE(first_localized, 0);
    EXPECT_LE(first_localized, 16) << "placed in the first part of the pass";
    EXPECT_EQ(localized, rows - first_localized) << "localized from then on";
  } else {
    EXPECT_GE(localized, static_cast<int>(std::ceil(0.95 * rows)));
  }
  EXPECT_EQ(within, localized) << "worst leaf-to-trunk error " << worst << " m";
  std::printf(
      "return on %s (odd frames, reversed, %s): %d/%d localized, worst leaf-to-trunk error "
      "%.3f m\n",
      name.c_str(), threaded ? "threaded at 10 Hz" : "inline", localized, rows, worst);
  std::filesystem::remove_all(tmp);
}

class ReplayReturn : public ::testing::TestWithParam<bool> {};

TEST_P(ReplayReturn, OddFramesInReverseLocalizeAgainstTheEvenFramesMap) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  fly_return(test::kitti_seq1_dir(), "kitti_odometry_seq1", GetParam());
}

// The same on a sequence the bench's renderer draws here (51 frames, 0.6 m apart over the
// village, turning 1 degree a frame), so that a clone without the shared data flies the replay
// tools' learn and return end to end too.
class RenderedReplayReturn : public ::testing::TestWithParam<bool> {};

TEST_P(RenderedReplayReturn, OddFramesInReverseLocalizeAgainstTheEvenFramesMap) {
  const std::string data =
      ::testing::TempDir() + "homeward_rendered_kitti_" + std::to_string(getpid());
  std::filesystem::remove_all(data);
  test::RenderedSequence(51, 0.6, 0.0175).write_kitti(data);
  fly_return(data, "a rendered sequence", GetParam());
  std::filesystem::remove_all(data);
}

INSTANTIATE_TEST_SUITE_P(Localization, RenderedReplayReturn, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? "Threaded" : "Inline";
                         });

// The learn pipeline that flies (PerceptionCore with its windowed refinement, through the real
// executable) on the whole shared sequence: the map it stores drifts at most 0.9% (0.81% refined,
// 0.88% online measured; the refinement runs in its thread, so which windows land before the
// end varies a little with the machine's load: the online bound keeps a margin).
TEST(ReplayLearn, TheRefinedMapOfTheSharedSequenceDriftsAtMostPointNinePercent) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  const std::string tmp = ::testing::TempDir() + "homeward_learn_" + std::to_string(getpid());
  std::filesystem::remove_all(tmp);
  std::filesystem::create_directories(tmp);
  const std::string data = test::kitti_seq1_dir();
  ASSERT_EQ(std::system((std::string(HOMEWARD_REPLAY_BIN) + " learn --dataset kitti:" + data +
                         " --trajectory " + tmp + "/t.tum --ground-truth " + data +
                         "/poses.txt > " + tmp + "/out.txt 2>/dev/null")
                            .c_str()),
            0);
  std::ifstream out(tmp + "/out.txt");
  double online = -1.0;
  double refined = -1.0;
  for (std::string line; std::getline(out, line);) {
    const auto open = line.find(" m (");
    if (open == std::string::npos) {
      continue;
    }
    const double percent = std::stod(line.substr(open + 4));
    (line.rfind("drift (refined map)", 0) == 0 ? refined : online) = percent;
    std::printf("%s\n", line.c_str());
  }
  ASSERT_GE(online, 0.0) << "no online drift line";
  ASSERT_GE(refined, 0.0) << "no refined drift line";
  EXPECT_LE(online, 1.0);
  EXPECT_LE(refined, 0.9);
  std::filesystem::remove_all(tmp);
}

INSTANTIATE_TEST_SUITE_P(Localization, ReplayReturn, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? "Threaded" : "Inline";
                         });

// EuRoC MAV (../shared/data/euroc_MH_01_easy_150_299: 150 pairs, 3.4 m of hand-held 6-DoF
// motion) through the flying pipeline, PerceptionCore with the windowed refinement: the
// trajectory written, against the ground truth composed with the rectified left camera's
// T_body_camera and aligned by Horn's method, as the EuRoC benchmark's ATE is. The bounds are
// the figures measured here (ATE RMSE 4.9 mm, aligned end point 0.16% of the path, from the
// first frame 0.29%) with 10% added.
TEST(ReplayLearn, TheEurocSlicesRefinedTrajectoryStaysWithinItsMeasuredAte) {
  if (!test::have_euroc_slice()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::euroc_slice_dir();
  }
  const std::string tmp = ::testing::TempDir() + "homeward_euroc_" + std::to_string(getpid());
  std::filesystem::remove_all(tmp);
  std::filesystem::create_directories(tmp);
  const std::string data = test::euroc_slice_dir();
  const std::string truth_csv = data + "/mav0/state_groundtruth_estimate0/data.csv";
  ASSERT_EQ(std::system((std::string(HOMEWARD_REPLAY_BIN) + " learn --dataset euroc:" + data +
                         " --trajectory " + tmp + "/t.tum --ground-truth " + truth_csv + " > " +
                         tmp + "/out.txt 2>&1")
                            .c_str()),
            0)
      << test::file_contents(tmp + "/out.txt");
  const auto estimate = read_tum(tmp + "/t.tum");
  const auto rows = read_euroc_ground_truth(truth_csv);
  drivers::EurocSource source(data, {});
  Eigen::Matrix4d T_bc;
  cv::cv2eigen(source.T_body_camera(), T_bc);
  std::vector<double> times;
  std::vector<Transform> est;
  for (const auto& p : estimate) {
    times.push_back(p.t_s);
    est.push_back(p.T_first_current);
  }
  ASSERT_EQ(est.size(), 150u);
  const std::vector<Transform> truth = euroc_camera_truth(rows, times, Transform(T_bc), 500000);
  const DriftStats aligned = aligned_drift(est, truth);
  const DriftStats from_first = drift(est, truth);
  std::printf(
      "EuRoC slice, refined: path %.2f m, ATE RMSE %.1f mm (Horn), end point %.2f%% "
      "(aligned), %.2f%% (from the first frame)\n",
      aligned.path_length_m, 1e3 * aligned.ate_rmse_m, aligned.end_drift_percent,
      from_first.end_drift_percent);
  EXPECT_LE(aligned.ate_rmse_m, 0.0054);
  EXPECT_LE(aligned.end_drift_percent, 0.18);
  EXPECT_LE(from_first.end_drift_percent, 0.32);
  std::filesystem::remove_all(tmp);
}

}  // namespace
}  // namespace homeward::perception
