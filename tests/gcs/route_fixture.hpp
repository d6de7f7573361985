#pragma once
// A three-waypoint mission for the ground station's tests (the waypoint files, the link).

#include "homeward/drivers/mission/mission_protocol.hpp"

namespace homeward::test {

inline drivers::mission::Mission three_waypoints() {
  drivers::mission::Mission m;
  for (int i = 0; i < 3; ++i) {
    auto& it = m.items[m.count++];
    it.command = drivers::mission::kCmdNavWaypoint;
    it.x = 502717000 + 900 * i;
    it.y = -1111760000 + 1400 * i;
    it.z = 12.0f;
  }
  return m;
}

}  // namespace homeward::test
