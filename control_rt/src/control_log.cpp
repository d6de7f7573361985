#include "homeward/control_rt/control_log.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "homeward/control_rt/position_uncertainty.hpp"
#include "homeward/flightlog/ulog_writer.hpp"

namespace homeward::control {
namespace {

using flightlog::as_float;
using flightlog::to_us;

}  // namespace

std::vector<flightlog::Topic> ControlLog::topics() {
  return {
      {"control_cycle",
       "uint64_t timestamp;uint8_t state;uint8_t rt_granted;uint16_t last_cause;"
       "uint32_t safety_flags;uint8_t send_setpoint;uint8_t send_gimbal;float cmd_roll;"
       "float cmd_pitch;float cmd_yaw_rate;float cmd_climb_rate;float gimbal_roll;"
       "float gimbal_pitch;float gimbal_yaw;float cross_track_m;float distance_to_home_m;"
       "float snapshot_age_ms;float wakeup_us;"},
      {"localization_snapshot",
       "uint64_t timestamp;uint64_t sequence;uint64_t image_timestamp;uint8_t phase;"
       "uint8_t localized;uint8_t vo_ok;uint8_t placed;uint32_t inliers;uint64_t trunk_vertex_id;"
       "float sigma_m;float distance_to_start_m;float capture_to_control_ms;"},
      {"state_transition", "uint64_t timestamp;uint8_t from;uint8_t to;uint16_t cause;"},
  };
}

void ControlLog::on_cycle(const ControlInputs& in, const ControlOutputs& out,
                          int64_t wakeup_ns) noexcept {
  uint8_t buf[flightlog::FlightRecorder::kMaxPayload];
  const auto& st = out.status;
  flightlog::UlogPacker c(buf, sizeof(buf));
  c.put(to_us(in.now_ns))
      .put(static_cast<uint8_t>(st.state))
      .put(st.rt_granted)
      .put(st.last_transition_cause)
      .put(st.safety_flags)
      .put(static_cast<uint8_t>(out.send_setpoint))
      .put(static_cast<uint8_t>(out.send_gimbal))
      .put(as_float(st.cmd_roll_rad))
      .put(as_float(st.cmd_pitch_rad))
      .put(as_float(st.cmd_yaw_rate_rad_s))
      .put(as_float(st.cmd_climb_rate_mps))
      .put(as_float(out.send_gimbal ? out.gimbal.roll_rad : 0.0))
      .put(as_float(out.send_gimbal ? out.gimbal.pitch_rad : 0.0))
      .put(as_float(out.send_gimbal ? out.gimbal.yaw_rad : 0.0))
      .put(as_float(st.cross_track_m))
      .put(as_float(st.distance_to_home_m))
      .put(as_float(st.snapshot_age_ms))
      .put(as_float(static_cast<double>(wakeup_ns) / 1e3));
  recorder_.record(kCycle, buf, c.size());

  if (in.snapshot != nullptr && in.snapshot_new) {
    const ipc::LocalizationSnapshot& s = *in.snapshot;
    const double sigma = position_sigma_m(s);  // the figure the safety monitor judges
    flightlog::UlogPacker p(buf, sizeof(buf));
    p.put(to_us(in.now_ns))
        .put(s.sequence)
        .put(to_us(s.image_t_ns))
        .put(static_cast<uint8_t>(s.phase))
        .put(static_cast<uint8_t>(s.localized))
        .put(static_cast<uint8_t>(s.vo_ok))
        .put(static_cast<uint8_t>(s.placed))
        .put(s.localization_inliers)
        .put(s.trunk_vertex_id)
        .put(as_float(sigma))
        .put(as_float(s.distance_to_start_m))
        .put(as_float(static_cast<double>(in.now_ns - s.image_t_ns) / 1e6));
    recorder_.record(kSnapshot, buf, p.size());
  }

  for (std::size_t i = 0; i < out.transition_count; ++i) {
    const Transition& t = out.transitions[i];
    flightlog::UlogPacker p(buf, sizeof(buf));
    p.put(to_us(t.t_ns))
        .put(static_cast<uint8_t>(t.from))
        .put(static_cast<uint8_t>(t.to))
        .put(static_cast<uint16_t>(t.cause));
    recorder_.record(kTransition, buf, p.size());
    char line[flightlog::FlightRecorder::kMaxText];
    std::snprintf(line, sizeof(line), "%s -> %s: %s", to_string(t.from), to_string(t.to),
                  to_string(t.cause));
    recorder_.text('6', to_us(t.t_ns), line);
  }
}

}  // namespace homeward::control
