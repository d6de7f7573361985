#include "homeward/gcs/waypoint_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "homeward/common/parse_number.hpp"
#include "homeward/drivers/mavlink/constants.hpp"

namespace homeward::gcs {

namespace dm = drivers::mission;
namespace mav = drivers::mavlink;

namespace {

constexpr int kFrameGlobal = 0;             // MAV_FRAME_GLOBAL (the home line)
constexpr int kFrameMission = 2;            // MAV_FRAME_MISSION
constexpr int kFrameGlobalRelativeAlt = 3;  // MAV_FRAME_GLOBAL_RELATIVE_ALT

// Altitudes relative to home a multirotor mission can mean: below home down a valley, up to
// the height a mission planner lets one plan. Outside it the number is a mistake (a typed -500
// or an overflowing 1e30, which the autopilot would take as given).
constexpr double kMinRelativeAltitude_m = -200.0;
constexpr double kMaxRelativeAltitude_m = 10000.0;

// The MAV_CMD ids (common.xml) a multirotor mission file may hold and ArduCopter's and PX4's
// mission engines run; any other is refused rather than sent on for the autopilot to skip.
struct KnownCommand {
  int id;
  const char* name;
  bool positional;  // a NAV command with a position: frame 3 only
};
constexpr KnownCommand kKnownCommands[] = {
    {16, "NAV_WAYPOINT", true},
    {17, "NAV_LOITER_UNLIM", true},
    {18, "NAV_LOITER_TURNS", true},
    {19, "NAV_LOITER_TIME", true},
    {20, "NAV_RETURN_TO_LAUNCH", false},
    {21, "NAV_LAND", true},
    {22, "NAV_TAKEOFF", true},
    {82, "NAV_SPLINE_WAYPOINT", true},
    {93, "NAV_DELAY", false},
    {112, "CONDITION_DELAY", false},
    {114, "CONDITION_DISTANCE", false},
    {115, "CONDITION_YAW", false},
    {177, "DO_JUMP", false},
    {178, "DO_CHANGE_SPEED", false},
    {179, "DO_SET_HOME", false},
    {183, "DO_SET_SERVO", false},
    {189, "DO_LAND_START", false},
    {195, "DO_SET_ROI_LOCATION", false},
    {201, "DO_SET_ROI", false},
    {203, "DO_DIGICAM_CONTROL", false},
    {205, "DO_MOUNT_CONTROL", false},
    {206, "DO_SET_CAM_TRIGG_DIST", false},
    {1000, "DO_GIMBAL_MANAGER_PITCHYAW", false},
};

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", v);
  return text;
}

const KnownCommand* known_command(int id) {
  for (const auto& c : kKnownCommands) {
    if (c.id == id) {
      return &c;
    }
  }
  return nullptr;
}

constexpr const char* kFieldNames[12] = {"index",    "current",   "frame",    "command",
                                         "param1",   "param2",    "param3",   "param4",
                                         "latitude", "longitude", "altitude", "autocontinue"};

// One item line's 12 fields as numbers; each field that is not one is named with its text.
struct ItemLine {
  long index = 0, current = 0, frame = 0, command = 0, autocontinue = 1;
  double p[4] = {};
  double lat = 0, lon = 0, alt = 0;
};

template <class Fail>
long integer_field(const std::string& text, int field, Fail&& fail) {
  const auto v = parse_long(text);
  if (!v) {
    fail(std::string("field ") + std::to_string(field + 1) + " (" + kFieldNames[field] + ") '" +
         text + "' is not a whole number");
  }
  return *v;
}

// A float field: finite and within float's range (it is sent as a float); NaN only where
// allow_nan, as MAVLink lets a command's parameter mean "unchanged" by NaN.
template <class Fail>
double real_field(const std::string& text, int field, bool allow_nan, Fail&& fail) {
  const auto v = parse_double(text);
  const bool nan_ok = v && allow_nan && std::isnan(*v);
  if (!v ||
      (!nan_ok && !(std::isfinite(*v) && std::abs(*v) <= std::numeric_limits<float>::max()))) {
    fail(std::string("field ") + std::to_string(field + 1) + " (" + kFieldNames[field] + ") '" +
         text + "' is not a finite number" + (allow_nan ? " (or nan)" : ""));
  }
  return *v;
}

template <class Fail>
ItemLine parse_item_line(const std::string& text, Fail&& fail) {
  std::istringstream s(text);
  std::vector<std::string> fields;
  for (std::string f; s >> f;) {
    fields.push_back(f);
  }
  if (fields.size() != 12) {
    fail(
        "expected 12 fields (index current frame command p1 p2 p3 p4 lat lon alt "
        "autocontinue), found " +
        std::to_string(fields.size()));
  }
  ItemLine l;
  l.index = integer_field(fields[0], 0, fail);
  l.current = integer_field(fields[1], 1, fail);
  l.frame = integer_field(fields[2], 2, fail);
  l.command = integer_field(fields[3], 3, fail);
  for (int i = 0; i < 4; ++i) {
    l.p[i] = real_field(fields[4 + i], 4 + i, true, fail);
  }
  l.lat = real_field(fields[8], 8, false, fail);
  l.lon = real_field(fields[9], 9, false, fail);
  l.alt = real_field(fields[10], 10, false, fail);
  l.autocontinue = integer_field(fields[11], 11, fail);
  return l;
}

// What a parsed line must also be to be flown: a known command in a frame it can have, its
// position on the Earth and its altitude one a multirotor can mean, flags 0 or 1.
template <class Fail>
void check_item(const ItemLine& l, Fail&& fail) {
  const KnownCommand* command = known_command(static_cast<int>(l.command));
  if (command == nullptr) {
    std::string known;
    for (const auto& c : kKnownCommands) {
      known += (known.empty() ? "" : ", ") + std::to_string(c.id) + " " + c.name;
    }
    fail("command " + std::to_string(l.command) + " is not one a mission may hold (" + known + ")");
  }
  if (l.frame != kFrameGlobalRelativeAlt && (l.frame != kFrameMission || command->positional)) {
    fail("frame " + std::to_string(l.frame) + " is not supported for " + command->name +
         (command->positional ? " (3: relative to home)"
                              : " (3: relative to home, or 2 for commands)"));
  }
  if (std::abs(l.lat) > 90.0 || std::abs(l.lon) > 180.0) {
    fail("position " + number(l.lat) + ", " + number(l.lon) +
         " is not on the Earth (latitude in [-90, 90], longitude in [-180, 180] degrees)");
  }
  if (command->positional && (l.alt < kMinRelativeAltitude_m || l.alt > kMaxRelativeAltitude_m)) {
    fail("altitude " + number(l.alt) + " m relative to home is outside [" +
         std::to_string(static_cast<int>(kMinRelativeAltitude_m)) + ", " +
         std::to_string(static_cast<int>(kMaxRelativeAltitude_m)) + "] m");
  }
  if ((l.current != 0 && l.current != 1) || (l.autocontinue != 0 && l.autocontinue != 1)) {
    fail("current and autocontinue must be 0 or 1");
  }
}

}  // namespace

dm::Mission read_waypoint_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(path + ": is not a regular file (a waypoint file is expected)");
  }
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read (" + std::strerror(errno) + ")");
  }
  std::string text;
  int line_no = 1;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + what);
  };
  if (!std::getline(in, text) || text.rfind("QGC WPL 110", 0) != 0) {
    fail("not a waypoint file (the first line must be \"QGC WPL 110\")");
  }
  dm::Mission m;
  long expected_index = -1;  // the first line's, 0 or 1; then one more each line
  while (std::getline(in, text)) {
    ++line_no;
    if (text.find_first_not_of(" \t\r") == std::string::npos) {
      continue;
    }
    const ItemLine l = parse_item_line(text, fail);
    if (expected_index < 0 && (l.index == 0 || l.index == 1)) {
      expected_index = l.index;
    }
    if (l.index != expected_index) {
      fail("index " + std::to_string(l.index) + " is out of order (expected " +
           std::to_string(std::max(expected_index, 0L)) + "): items are numbered in order");
    }
    ++expected_index;
    if (l.index == 0 && l.frame == kFrameGlobal) {
      continue;  // the home position: the autopilot has its own
    }
    check_item(l, fail);
    if (m.count >= dm::kMaxItems) {
      fail("more than " + std::to_string(dm::kMaxItems) + " items");
    }
    dm::Item& it = m.items[m.count++];
    it.command = static_cast<uint16_t>(l.command);
    it.frame = l.frame == kFrameMission ? static_cast<uint8_t>(kFrameMission)
                                        : mav::kFrameGlobalRelativeAltInt;
    it.autocontinue = l.autocontinue != 0 ? 1 : 0;
    it.param1 = static_cast<float>(l.p[0]);
    it.param2 = static_cast<float>(l.p[1]);
    it.param3 = static_cast<float>(l.p[2]);
    it.param4 = static_cast<float>(l.p[3]);
    it.x = static_cast<int32_t>(std::lround(l.lat * 1e7));
    it.y = static_cast<int32_t>(std::lround(l.lon * 1e7));
    it.z = static_cast<float>(l.alt);
  }
  if (m.count == 0) {
    fail("no mission items");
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
