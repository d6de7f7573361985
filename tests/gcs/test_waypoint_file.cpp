// The waypoint files the operator's tools read and write (QGroundControl's WPL 110 text), and
// their errors with path and line.

#include <gtest/gtest.h>

#include "route_fixture.hpp"

#include <sys/stat.h>

#include <cmath>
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

// Each bad line is refused with the file, the line and what is wrong with it: NaN and
// overflowing numbers were answered "expected 12 fields"; altitudes of 1e30 m or -500 m,
// unknown command ids and out-of-order indices were sent on to the autopilot.
TEST(WaypointFile, EachBadItemIsRefusedSayingWhatIsWrongWithIt) {
  const std::string path = ::testing::TempDir() + "homeward_bad_items.waypoints";
  const std::string home = "0\t1\t0\t16\t0\t0\t0\t0\t50.27\t-111.17\t0\t1\n";
  struct Case {
    const char* item;
    const char* says;
  };
  const Case cases[] = {
      {"1 0 3 16 0 0 0 0 nan -111.17 30 1", "field 9 (latitude) 'nan' is not a finite number"},
      {"1 0 3 16 0 0 0 0 50.27 -111.17 1e400 1", "field 11 (altitude) '1e400'"},
      {"1 0 3 16 0 0 0 0 50.27 -111.17 1e30 1", "altitude 1e+30 m relative to home"},
      {"1 0 3 16 0 0 0 0 50.27 -111.17 -500 1", "altitude -500 m relative to home"},
      {"1 0 3 16 0 0 0 0 50.27 -111.17 20000 1", "is outside [-200, 10000] m"},
      {"1 0 3 31337 0 0 0 0 50.27 -111.17 30 1", "command 31337 is not one a mission may hold"},
      {"3 0 3 16 0 0 0 0 50.27 -111.17 30 1", "index 3 is out of order (expected 1)"},
      {"1 0 3 16 0 0 0 inf 50.27 -111.17 30 1", "field 8 (param4) 'inf' is not a finite number"},
      {"1 0 3 16 0 0 0 0 50.27 -111.17 30 2", "current and autocontinue must be 0 or 1"},
      {"1 0 3 16x 0 0 0 0 50.27 -111.17 30 1", "field 4 (command) '16x' is not a whole number"},
      {"1 0 2 16 0 0 0 0 50.27 -111.17 30 1", "frame 2 is not supported for NAV_WAYPOINT"},
      {"1 0 3 16 0 0 0 0 95 -111.17 30 1", "is not on the Earth"},
      {"1 0 3 16 0 0 0 0 50.27 -111.17 30", "expected 12 fields"},
  };
  for (const Case& c : cases) {
    std::ofstream(path) << "QGC WPL 110\n" << home << c.item << "\n";
    try {
      read_waypoint_file(path);
      ADD_FAILURE() << "accepted: " << c.item;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ":3: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  // A second item out of order, and NaN where MAVLink means "unchanged" (a yaw): fine.
  std::ofstream(path) << "QGC WPL 110\n"
                      << home << "1 0 3 16 0 0 0 nan 50.27 -111.17 30 1\n"
                      << "1 0 3 16 0 0 0 0 50.28 -111.17 30 1\n";
  EXPECT_THROW(read_waypoint_file(path), std::runtime_error);
  std::ofstream(path) << "QGC WPL 110\n"
                      << home << "1 0 3 16 0 0 0 nan 50.27 -111.17 30 1\n"
                      << "2 0 2 178 1 5 -1 0 0 0 0 1\n";
  const auto m = read_waypoint_file(path);
  EXPECT_EQ(m.count, 2);
  EXPECT_TRUE(std::isnan(m.items[0].param4));
}

TEST(WaypointFile, AFileThatIsNotARegularFileIsRefusedWithoutBlocking) {
  const std::string fifo = ::testing::TempDir() + "homeward_fifo.waypoints";
  std::filesystem::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(read_waypoint_file(fifo), std::runtime_error);
  std::filesystem::remove(fifo);
  EXPECT_THROW(read_waypoint_file(::testing::TempDir()), std::runtime_error) << "a directory";
}

}  // namespace
}  // namespace homeward::gcs
