// The waypoint files the operator's tools read and write (QGroundControl's WPL 110 text), and
// their errors with path and line.

#include <gtest/gtest.h>

#include "route_fixture.hpp"

#include <filesystem>
#include <fstream>

#include "homeward/gcs/waypoint_file.hpp"

namespace homeward::gcs {
namespace {

namespace mav = drivers::mavlink;

using test::three_waypoints;

TEST(WaypointFile, RoundTripsAMissionThroughTheFileTheToolsRead) {
  const std::string path = ::testing::TempDir() + "homeward_route.waypoints";
  auto m = three_waypoints();
  m.items[1].param1 = 2.5f;
  write_waypoint_file(path, m);
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "QGC WPL 110");
  const auto back = read_waypoint_file(path);
  ASSERT_EQ(back.count, m.count) << "the home line is not a mission item";
  for (int i = 0; i < m.count; ++i) {
    EXPECT_EQ(back.items[i].x, m.items[i].x);
    EXPECT_EQ(back.items[i].y, m.items[i].y);
    EXPECT_FLOAT_EQ(back.items[i].z, m.items[i].z);
    EXPECT_FLOAT_EQ(back.items[i].param1, m.items[i].param1);
    EXPECT_EQ(back.items[i].frame, mav::kFrameGlobalRelativeAltInt);
  }
}

TEST(WaypointFile, AMalformedLineIsReportedWithItsPathAndLine) {
  const std::string path = ::testing::TempDir() + "homeward_bad.waypoints";
  std::ofstream(path) << "QGC WPL 110\n"
                      << "0\t1\t0\t16\t0\t0\t0\t0\t50.27\t-111.17\t0\t1\n"
                      << "1\t0\t3\t16\t0\t0\t0\t0\t50.27\t-111.17\n";
  try {
    read_waypoint_file(path);
    FAIL() << "accepted a line with 10 fields";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "not a mission\n";
  EXPECT_THROW(read_waypoint_file(path), std::runtime_error);
  std::ofstream(path) << "QGC WPL 110\n1\t0\t1\t16\t0\t0\t0\t0\t5\t5\t10\t1\n";
  EXPECT_THROW(read_waypoint_file(path), std::runtime_error) << "a local (NED) frame";
}

}  // namespace
}  // namespace homeward::gcs
