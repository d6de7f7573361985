#include "homeward/gcs/waypoint_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "homeward/drivers/mavlink/constants.hpp"

namespace homeward::gcs {

namespace dm = drivers::mission;
namespace mav = drivers::mavlink;

namespace {

constexpr int kFrameGlobal = 0;             // MAV_FRAME_GLOBAL (the home line)
constexpr int kFrameMission = 2;            // MAV_FRAME_MISSION
constexpr int kFrameGlobalRelativeAlt = 3;  // MAV_FRAME_GLOBAL_RELATIVE_ALT

}  // namespace

dm::Mission read_waypoint_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  auto fail = [&](int line, const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line) + ": " + what);
  };
  std::string text;
  int line_no = 1;
  if (!std::getline(in, text) || text.rfind("QGC WPL 110", 0) != 0) {
    fail(1, "not a waypoint file (the first line must be \"QGC WPL 110\")");
  }
  dm::Mission m;
  while (std::getline(in, text)) {
    ++line_no;
    if (text.find_first_not_of(" \t\r") == std::string::npos) {
      continue;
    }
    std::istringstream s(text);
    int index = 0, current = 0, frame = 0, command = 0, autocontinue = 1;
    double p[4] = {};
    double lat = 0, lon = 0, alt = 0;
    if (!(s >> index >> current >> frame >> command >> p[0] >> p[1] >> p[2] >> p[3] >> lat >> lon >>
          alt >> autocontinue)) {
      fail(line_no,
           "expected 12 fields: index current frame command p1 p2 p3 p4 lat lon alt "
           "autocontinue");
    }
    if (index == 0 && frame == kFrameGlobal) {
      continue;  // the home position: the autopilot has its own
    }
    if (frame != kFrameGlobalRelativeAlt && frame != kFrameMission) {
      fail(line_no, "frame " + std::to_string(frame) +
                        " is not supported (3: relative to home, or 2 for commands)");
    }
    if (std::abs(lat) > 90.0 || std::abs(lon) > 180.0 || !std::isfinite(alt)) {
      fail(line_no, "position out of range");
    }
    if (command < 0 || command > 65535) {
      fail(line_no, "command out of range");
    }
    if (m.count >= dm::kMaxItems) {
      fail(line_no, "more than " + std::to_string(dm::kMaxItems) + " items");
    }
    dm::Item& it = m.items[m.count++];
    it.command = static_cast<uint16_t>(command);
    it.frame = frame == kFrameMission ? static_cast<uint8_t>(kFrameMission)
                                      : mav::kFrameGlobalRelativeAltInt;
    it.autocontinue = autocontinue != 0 ? 1 : 0;
    it.param1 = static_cast<float>(p[0]);
    it.param2 = static_cast<float>(p[1]);
    it.param3 = static_cast<float>(p[2]);
    it.param4 = static_cast<float>(p[3]);
    it.x = static_cast<int32_t>(std::lround(lat * 1e7));
    it.y = static_cast<int32_t>(std::lround(lon * 1e7));
    it.z = static_cast<float>(alt);
  }
  if (m.count == 0) {
    fail(line_no, "no mission items");
  }
  return m;
}

void write_waypoint_file(const std::string& path, const dm::Mission& m) {
  std::ofstream out(path);
  if (!out) {
    throw std::runtime_error(path + ": cannot be written");
  }
  out << "QGC WPL 110\n";
  char line[256];
  // Home: the first item with a position.
  int32_t home_lat = 0, home_lon = 0;
  for (uint16_t i = 0; i < m.count; ++i) {
    if (m.items[i].x != 0 || m.items[i].y != 0) {
      home_lat = m.items[i].x;
      home_lon = m.items[i].y;
      break;
    }
  }
  std::snprintf(line, sizeof(line), "0\t1\t%d\t16\t0\t0\t0\t0\t%.7f\t%.7f\t0\t1\n", kFrameGlobal,
                home_lat * 1e-7, home_lon * 1e-7);
  out << line;
  for (uint16_t i = 0; i < m.count; ++i) {
    const dm::Item& it = m.items[i];
    const int frame = it.frame == mav::kFrameMission ? kFrameMission : kFrameGlobalRelativeAlt;
    std::snprintf(line, sizeof(line),
                  "%u\t0\t%d\t%u\t%.9g\t%.9g\t%.9g\t%.9g\t%.7f\t%.7f\t%.9g\t%u\n",
                  static_cast<unsigned>(i + 1), frame, static_cast<unsigned>(it.command),
                  static_cast<double>(it.param1), static_cast<double>(it.param2),
                  static_cast<double>(it.param3), static_cast<double>(it.param4), it.x * 1e-7,
                  it.y * 1e-7, static_cast<double>(it.z), static_cast<unsigned>(it.autocontinue));
    out << line;
  }
  if (!out.flush()) {
    throw std::runtime_error(path + ": write failed");
  }
}

}  // namespace homeward::gcs
