#pragma once
// What perception is to do, decided by control from its own state: perception follows the
// mode in VehicleState and nothing else (not the operator's raw commands, which control may
// deny). Pure: the tests drive it as a table.
//
//   LEARN, and a HOLD that resumes LEARN          map
//   RETURN, HOME_HOVER, a HOLD that resumes them  localize; but while the map was being built
//                                                 and the autopilot is not yet in homeward's
//                                                 OFFBOARD, map (the vehicle drifts on under the
//                                                 autopilot, and the return must start from a
//                                                 vertex where it really is)
//   IDLE, MANUAL                                  unchanged: a pilot flying under GPS after a
//                                                 learn flies the route on (the map goes on); a
//                                                 pilot who took over a return leaves perception
//                                                 placed, for the return asked for next

#include "homeward/common/flight_mode.hpp"
#include "homeward/control_rt/transition.hpp"
#include "homeward/ipc/perception_mode.hpp"

namespace homeward::control {

ipc::PerceptionMode next_perception_mode(ipc::PerceptionMode current, State state, State resume,
                                         FlightMode autopilot_mode);

}  // namespace homeward::control
