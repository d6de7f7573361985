#include "homeward/hil/mission_judge.hpp"

#include "homeward/common/clock.hpp"

namespace homeward::hil {

void MissionJudge::finish(const std::string& result, int64_t t_ns, int64_t linger_ns) {
  if (end_at_ < 0) {
    result_ = result;
    end_at_ = t_ns + linger_ns;
  }
}

void MissionJudge::on_tick(const Tick& k) {
  if (k.at_home) {
    if (home_since_ < 0) {
      home_since_ = k.t_ns;
    }
    if (k.t_ns - home_since_ >= seconds_to_ns(config_.hover_s - 2.0)) {
      hover_.push_back(k.p_enu);
    }
    if (k.t_ns - home_since_ >= seconds_to_ns(config_.hover_s)) {
      finish("home", k.t_ns, 0);
    }
  } else {
    home_since_ = -1;
    hover_.clear();
  }
  if (k.manual_after_gps_loss) {
    finish("manual", k.t_ns, 3 * kNsPerSecond);
  }
  const bool airborne_expected = k.mission_started && k.t_ns > config_.airborne_after_ns;
  if (k.collided && airborne_expected && !k.landing) {
    finish("crash", k.t_ns, 0);
  }
  if (k.landed && airborne_expected && k.landing) {
    finish(k.touchdown_speed_mps > 1.5 ? "crash" : "failsafe", k.t_ns, 0);
  }
  if (k.t_ns >= config_.timeout_ns) {
    finish("timeout", k.t_ns, 0);
  }
}

}  // namespace homeward::hil
