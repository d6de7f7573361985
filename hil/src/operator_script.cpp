#include "homeward/hil/operator_script.hpp"

#include <utility>

namespace homeward::hil {

OperatorScript::OperatorScript(drivers::mission::Mission route, std::string plan_path,
                               double route_altitude_m)
    : route_(std::move(route)),
      plan_path_(std::move(plan_path)),
      route_altitude_m_(route_altitude_m) {}

void OperatorScript::tick(int64_t t, const Vehicle& vehicle, ScriptedOperator& op) {
  if (!upload_started_ && vehicle.ready_for_route) {
    op.upload_route(route_, plan_path_, t);
    upload_started_ = true;
  }
  // Asked every tick once the upload began: it prints the companion's mission lines as they come.
  const bool accepted = upload_started_ && op.autopilot_accepted();
  if (!mission_started_ && accepted && vehicle.ready_to_start) {
    op.say(ipc::CommandType::kStartMission);
    mission_started_ = true;
  }
  if (mission_started_ && !learn_sent_ && vehicle.flying_mission &&
      vehicle.altitude_m >= route_altitude_m_ - 0.5) {
    op.say(ipc::CommandType::kLearn);
    learn_sent_ = true;
  }
}

}  // namespace homeward::hil
