#pragma once
// What the bench's operator does when, the same for both mission runners: the route goes up as
// a waypoint mission once the vehicle is ready for it, MISSION_START once the autopilot has
// accepted it and the vehicle is armed, and the learn phase starts once the autopilot flies the
// mission within half a metre of the route's altitude. Each runner says what it sees of the
// vehicle; the script speaks through the ScriptedOperator, over the signed ground link.

#include <cstdint>
#include <string>

#include "homeward/drivers/mission/mission_protocol.hpp"
#include "homeward/hil/scripted_operator.hpp"

namespace homeward::hil {

class OperatorScript {
 public:
  /// What the runner sees of the vehicle on this tick.
  struct Vehicle {
    bool ready_for_route = false;  // the companion is up and the autopilot can store a mission
    bool ready_to_start = false;   // armed on the pad (ArduPilot SITL: its pre-arm checks passed)
    bool flying_mission = false;   // the autopilot reports its mission mode
    double altitude_m = 0.0;       // true height above home
  };

  /// route: the scenario's route as a mission; plan_path: where its waypoint file is written.
  OperatorScript(drivers::mission::Mission route, std::string plan_path, double route_altitude_m);

  void tick(int64_t t, const Vehicle& vehicle, ScriptedOperator& op);

  bool mission_started() const { return mission_started_; }
  bool learn_sent() const { return learn_sent_; }

 private:
  drivers::mission::Mission route_;
  std::string plan_path_;
  double route_altitude_m_;
  bool upload_started_ = false;
  bool mission_started_ = false;
  bool learn_sent_ = false;
};

}  // namespace homeward::hil
