#pragma once
// How a bench mission ends, judged the same way by the lockstep and the real-time runner:
// home (hovering at the start of the route for the scenario's hover time), manual (the
// autopilot handed to the pilot after GPS loss), crash (into a container, or a hard landing),
// failsafe (the autopilot landed it), or timeout. The first verdict stands; some linger so
// that the report shows what followed. Pure logic on the runner's clock.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace homeward::hil {

class MissionJudge {
 public:
  struct Config {
    double hover_s = 5.0;           // hover at home this long to end "home"
    int64_t timeout_ns = 0;         // the scenario's effective timeout
    int64_t airborne_after_ns = 0;  // after the mission start: touching down is an event
  };
  struct Tick {
    int64_t t_ns = 0;
    bool at_home = false;  // hovering at the start of the route
    bool manual_after_gps_loss = false;
    bool mission_started = false;
    bool collided = false;
    bool landing = false;  // the autopilot is in LAND
    bool landed = false;
    double touchdown_speed_mps = 0.0;
    Eigen::Vector3d p_enu = Eigen::Vector3d::Zero();
  };

  explicit MissionJudge(const Config& config) : config_(config) {}

  void on_tick(const Tick& tick);
  /// A verdict from elsewhere (the autopilot's failsafe); lingers linger_ns before the end.
  void finish(const std::string& result, int64_t t_ns, int64_t linger_ns);

  bool decided() const { return end_at_ >= 0; }
  bool over(int64_t t_ns) const { return end_at_ >= 0 && t_ns >= end_at_; }
  const std::string& result() const { return result_; }
  /// Positions over the last two seconds of the hover at home (for the home error).
  const std::vector<Eigen::Vector3d>& hover_positions() const { return hover_; }

 private:
  Config config_;
  std::string result_;
  int64_t end_at_ = -1;
  int64_t home_since_ = -1;
  std::vector<Eigen::Vector3d> hover_;
};

}  // namespace homeward::hil
