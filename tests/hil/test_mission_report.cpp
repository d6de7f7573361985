// The report as the paper reports a run: the cross-track at the corners apart from the straights,
// and where the return could not localize.

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "homeward/hil/mission_report.hpp"
#include "homeward/hil/scenario.hpp"

namespace homeward::hil {
namespace {

// An L learned along (0,0) -> (50,0) -> (50,50), flown back 0.2 m off on the straights and
// 1.5 m off within 5 m of the corner.
MissionRecord l_shaped_return() {
  MissionRecord r;
  for (int i = 0; i <= 50; ++i) {
    r.learned_path.emplace_back(i, 0.0, 12.0);
  }
  for (int i = 1; i <= 50; ++i) {
    r.learned_path.emplace_back(50.0, i, 12.0);
  }
  for (int i = 0; i <= 100; ++i) {
    TickSample t;
    t.returning = true;
    const bool near_corner = std::abs(i - 50) <= 5;
    const double off = near_corner ? 1.5 : 0.2;
    t.p = i <= 50 ? Eigen::Vector3d(i, -off, 12.0) : Eigen::Vector3d(50.0 + off, i - 50, 12.0);
    r.ticks.push_back(t);
  }
  return r;
}

TEST(MissionReport, CrossTrackAtTheCornersIsReportedApartFromTheStraights) {
  const MissionRecord r = l_shaped_return();
  const CrossTrack xt = cross_track(r, 0.0);
  const std::vector<Eigen::Vector2d> route = {{0.0, 0.0}, {50.0, 0.0}, {50.0, 50.0}};
  const CornerSplit split = split_at_corners(xt, r, route, 10.0);
  EXPECT_NEAR(split.corners.max, 1.5, 1e-9);
  EXPECT_NEAR(split.straights.max, 0.2, 1e-9);
  EXPECT_NEAR(split.straights.rms, 0.2, 1e-9);
  EXPECT_EQ(split.corners.count + split.straights.count, xt.error_m.size());
  EXPECT_EQ(split.corners.count, 21u) << "the samples within 10 m of the corner's station";
}

TEST(MissionReport, AStraightRouteHasNoCorners) {
  MissionRecord r = l_shaped_return();
  const CrossTrack xt = cross_track(r, 0.0);
  const std::vector<Eigen::Vector2d> straight = {{0.0, 0.0}, {25.0, 0.0}, {50.0, 0.0}};
  const CornerSplit split = split_at_corners(xt, r, straight, 10.0);
  EXPECT_EQ(split.corners.count, 0u);
  EXPECT_EQ(split.straights.count, xt.error_m.size());
}

TEST(MissionReport, UnlocalizedKeyframesAreReportedAsTheStretchesTheyMake) {
  std::vector<KeyframeSample> k(10);
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i].t_s = static_cast<double>(i);
    k[i].p = Eigen::Vector3d(10.0 * i, 0.0, 12.0);
    k[i].localized = !(i == 2 || i == 3 || i == 4 || i == 8);
  }
  EXPECT_EQ(failed_stretches_json(k),
            "[{\"from_t_s\": 2, \"to_t_s\": 4, \"keyframes\": 3, \"east_m\": 20, \"north_m\": 0}, "
            "{\"from_t_s\": 8, \"to_t_s\": 8, \"keyframes\": 1, \"east_m\": 80, \"north_m\": 0}]");
  for (auto& s : k) {
    s.localized = true;
  }
  EXPECT_EQ(failed_stretches_json(k), "[]");
}

// A fault the mission ended before was reported at 0 s and the mission passed: now its time is
// null and the report fails it as a case not flown.
TEST(MissionReport, AFaultThatWasNeverInjectedFailsTheMissionAndHasNoTime) {
  const std::string dir =
      ::testing::TempDir() + "homeward_report_fault_" + std::to_string(static_cast<long>(getpid()));
  std::filesystem::create_directories(dir);
  MissionRecord r = l_shaped_return();
  r.result = "home";
  FaultRecord injected;
  injected.type = "gps_jump";
  injected.at_s = 3.0;
  r.faults = {injected};
  bool pass = false;
  const std::string flown = write_report(Scenario{}, r, {}, dir, pass);
  EXPECT_EQ(flown.find("never injected"), std::string::npos) << flown;
  FaultRecord never;
  never.type = "gps_jump";
  r.faults = {never};
  const std::string not_flown = write_report(Scenario{}, r, {}, dir, pass);
  EXPECT_FALSE(pass);
  EXPECT_NE(not_flown.find("fault gps_jump was never injected (the mission ended first)"),
            std::string::npos)
      << not_flown;
  EXPECT_NE(fault_json(never).find("\"at_s\": null"), std::string::npos) << fault_json(never);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace homeward::hil
