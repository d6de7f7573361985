#include "homeward/hil/mission_report.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "homeward/control_rt/path_follower.hpp"
#include "homeward/hil/report_plots.hpp"

namespace homeward::hil {

Stats stats_of(std::vector<double> v) {
  Stats s;
  s.count = v.size();
  if (v.empty()) {
    return s;
  }
  std::sort(v.begin(), v.end());
  auto q = [&](double f) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(f * static_cast<double>(v.size())))];
  };
  double sq = 0.0;
  for (double x : v) {
    sq += x * x;
  }
  s.rms = std::sqrt(sq / static_cast<double>(v.size()));
  s.p10 = q(0.10);
  s.p50 = s.median = q(0.5);
  s.p95 = q(0.95);
  s.p99 = q(0.99);
  s.max = v.back();
  return s;
}

CrossTrack cross_track(const MissionRecord& r, double altitude_offset_m) {
  CrossTrack out;
  const auto& path = r.learned_path;
  if (path.size() < 2) {
    return out;
  }
  std::vector<double> station(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i) {
    station[i] = station[i - 1] + (path[i] - path[i - 1]).norm();
  }
  const Eigen::Vector3d offset(0.0, 0.0, altitude_offset_m);
  for (const auto& t : r.ticks) {
    if (!t.returning) {
      continue;
    }
    double best = 1e18, best_s = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) {
      const Eigen::Vector3d a = path[i - 1] + offset;
      const Eigen::Vector3d ab = path[i] - path[i - 1];
      const double len2 = ab.squaredNorm();
      const double u = len2 > 1e-12 ? std::clamp((t.p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const double d = (a + u * ab - t.p).norm();
      if (d < best) {
        best = d;
        best_s = station[i - 1] + u * std::sqrt(len2);
      }
    }
    out.station_m.push_back(best_s);
    out.error_m.push_back(best);
  }
  return out;
}

CornerSplit split_at_corners(const CrossTrack& xt, const MissionRecord& r,
                             const std::vector<Eigen::Vector2d>& route, double corner_radius_m) {
  // Each turning waypoint's station: where the learned path passes nearest to it.
  const auto& path = r.learned_path;
  std::vector<double> station(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i) {
    station[i] = station[i - 1] + (path[i] - path[i - 1]).norm();
  }
  std::vector<double> corners;
  for (std::size_t w = 1; w + 1 < route.size() && !path.empty(); ++w) {
    const Eigen::Vector2d in = route[w] - route[w - 1], out = route[w + 1] - route[w];
    if (in.norm() < 1e-6 || out.norm() < 1e-6 ||
        in.normalized().dot(out.normalized()) > std::cos(20.0 * M_PI / 180.0)) {
      continue;
    }
    std::size_t nearest = 0;
    for (std::size_t i = 1; i < path.size(); ++i) {
      if ((path[i].head<2>() - route[w]).norm() < (path[nearest].head<2>() - route[w]).norm()) {
        nearest = i;
      }
    }
    corners.push_back(station[nearest]);
  }
  std::vector<double> at_corners, on_straights;
  for (std::size_t k = 0; k < xt.error_m.size(); ++k) {
    bool corner = false;
    for (double c : corners) {
      corner = corner || std::abs(xt.station_m[k] - c) <= corner_radius_m;
    }
    (corner ? at_corners : on_straights).push_back(xt.error_m[k]);
  }
  return CornerSplit{stats_of(at_corners), stats_of(on_straights)};
}

KeyframeSample keyframe_sample(const MissionRecord& r, double t_s, const Eigen::Vector3d& p,
                               double yaw, const Eigen::Matrix3d& C_world_sensor, bool localized,
                               int inliers) {
  KeyframeSample k;
  k.t_s = t_s;
  k.p = p;
  k.localized = localized;
  k.inliers = inliers;
  const TickSample* nearest = nullptr;
  double best = 1e18;
  for (const auto& l : r.learned_ticks) {
    const double d = (l.p - p).head<2>().squaredNorm();
    if (d < best) {
      best = d;
      nearest = &l;
    }
  }
  if (nearest != nullptr) {
    const Eigen::AngleAxisd aa(nearest->C_world_sensor.transpose() * C_world_sensor);
    k.camera_error_deg = std::abs(aa.angle()) * 180.0 / M_PI;
    k.vehicle_error_deg = std::abs(std::remainder(yaw - nearest->yaw, 2.0 * M_PI)) * 180.0 / M_PI;
  }
  return k;
}

Stats return_ground_speed(const MissionRecord& r) {
  std::vector<double> speed;
  for (std::size_t i = 1; i < r.ticks.size(); ++i) {
    const TickSample& a = r.ticks[i - 1];
    const TickSample& b = r.ticks[i];
    if (a.state == "RETURN" && b.state == "RETURN" && b.t_s > a.t_s) {
      speed.push_back((b.p - a.p).head<2>().norm() / (b.t_s - a.t_s));
    }
  }
  return stats_of(speed);
}

std::array<double, 5> return_speed_limits_s(const MissionRecord& r) {
  std::array<double, 5> seconds{};
  for (std::size_t i = 1; i < r.ticks.size(); ++i) {
    const TickSample& b = r.ticks[i];
    if (b.state == "RETURN" && b.speed_limit < seconds.size()) {
      seconds[b.speed_limit] += b.t_s - r.ticks[i - 1].t_s;
    }
  }
  return seconds;
}

double return_duration_s(const MissionRecord& r) {
  double start = -1.0;
  for (const auto& t : r.transitions) {
    if (t.to == "RETURN" && start < 0.0) {
      start = t.t_s;
    } else if (t.to == "HOME_HOVER" && start >= 0.0) {
      return t.t_s - start;
    }
  }
  return -1.0;
}

void set_home_error(MissionRecord& r, const std::vector<Eigen::Vector3d>& hover,
                    double altitude_offset_m) {
  if (!r.home || hover.empty()) {
    return;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : hover) {
    mean += p;
  }
  mean /= static_cast<double>(hover.size());
  const Eigen::Vector3d home = *r.home + Eigen::Vector3d(0, 0, altitude_offset_m);
  r.home_error_m = (mean - home).norm();
  r.home_error_horizontal_m = (mean - home).head<2>().norm();
}

namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string num(double v) {
  if (!std::isfinite(v)) {
    return "null";
  }
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

// Seconds of the return by what set its speed, by the follower's names for them.
std::string speed_limits_json(const MissionRecord& r) {
  const std::array<double, 5> s = return_speed_limits_s(r);
  std::string out = "{";
  for (std::size_t i = 0; i < s.size(); ++i) {
    out += std::string(i ? ", " : "") + "\"" +
           control::to_string(static_cast<control::SpeedLimit>(i)) + "\": " + num(s[i]);
  }
  return out + "}";
}


std::string lighting_json(const Lighting& l) {
  return "{\"sun_azimuth_deg\": " + num(l.sun_azimuth_deg) +
         ", \"sun_elevation_deg\": " + num(l.sun_elevation_deg) +
         ", \"exposure_ev\": " + num(l.exposure_ev) + "}";
}

}  // namespace

// The stretches of the return whose keyframes were not localized, where and when each began
// and how many keyframes it held: what an operator needs to see which part of the route the
// live view could not match (one entry per stretch, not per keyframe).
std::string failed_stretches_json(const std::vector<KeyframeSample>& keyframes) {
  std::string out = "[";
  for (std::size_t i = 0; i < keyframes.size();) {
    if (keyframes[i].localized) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < keyframes.size() && !keyframes[end].localized) {
      ++end;
    }
    const KeyframeSample& k = keyframes[i];
    out += (out.size() > 1 ? ", " : "") + std::string("{\"from_t_s\": ") + num(k.t_s) +
           ", \"to_t_s\": " + num(keyframes[end - 1].t_s) +
           ", \"keyframes\": " + std::to_string(end - i) + ", \"east_m\": " + num(k.p.x()) +
           ", \"north_m\": " + num(k.p.y()) + "}";
    i = end;
  }
  return out + "]";
}

std::string fault_json(const FaultRecord& f) {
  auto ms = [](double v) { return v < 0.0 ? std::string("null") : num(v); };
  std::ostringstream j;
  j << "{\"type\": " << json_string(f.type) << ", \"at_s\": " << ms(f.at_s)
    << ", \"expected\": " << json_string(f.expected)
    << ", \"observed\": " << json_string(f.observed)
    << ", \"detected_after_ms\": " << ms(f.detected_after_ms)
    << ", \"acted_after_ms\": " << ms(f.acted_after_ms) << ", \"action\": " << json_string(f.action)
    << ", \"map_intact\": " << (f.map_intact ? "true" : "false")
    << ", \"map_coverage\": " << ms(f.map_coverage)
    << ", \"manual_after_ms\": " << ms(f.manual_after_ms) << ", \"mode_requests_after_takeover\": "
    << (f.mode_requests_after_takeover < 0 ? std::string("null")
                                           : std::to_string(f.mode_requests_after_takeover))
    << ", \"hold_drift_m\": " << ms(f.hold_drift_m)
    << ", \"hold_speed_mps\": " << ms(f.hold_speed_mps)
    << ", \"failsafe_drift_m\": " << ms(f.failsafe_drift_m)
    << ", \"result\": " << json_string(f.result) << ", \"pass\": " << (f.pass ? "true" : "false")
    << "}";
  return j.str();
}

namespace {

// The scenario's pass criteria against the run: empty when it passed.
std::vector<std::string> failed_criteria(const Scenario& sc, const MissionRecord& r,
                                         const Stats& ct, double success) {
  std::vector<std::string> failures;
  if (r.result != "home") {
    failures.push_back("result is " + r.result + ", not home");
  }
  if (ct.count == 0 || ct.max > sc.pass.cross_track_max_m) {
    failures.push_back("cross-track max " + num(ct.max) + " m > " + num(sc.pass.cross_track_max_m) +
                       " m");
  }
  if (ct.rms > sc.pass.cross_track_rms_m) {
    failures.push_back("cross-track rms " + num(ct.rms) + " m > " + num(sc.pass.cross_track_rms_m) +
                       " m");
  }
  if (r.home_error_m < 0.0 || r.home_error_m > sc.pass.home_error_max_m) {
    failures.push_back("home error " + num(r.home_error_m) + " m > " +
                       num(sc.pass.home_error_max_m) + " m");
  }
  if (success < sc.pass.min_localization_rate) {
    failures.push_back("localization success " + num(success) + " < " +
                       num(sc.pass.min_localization_rate));
  }
  // A fault the mission ended before is a case not flown: never a pass.
  for (const FaultRecord& f : r.faults) {
    if (f.at_s < 0.0) {
      failures.push_back("fault " + f.type + " was never injected (the mission ended first)");
    }
  }
  return failures;
}

void scenario_json(std::ostream& j, const Scenario& sc, const MissionRecord& r, bool pass,
                   const std::vector<std::string>& failures) {
  j << "  \"scenario\": " << json_string(sc.name) << ",\n";
  j << "  \"mode\": " << json_string(r.mode) << ",\n";
  j << "  \"result\": " << json_string(r.result) << ",\n";
  j << "  \"pass\": " << (pass ? "true" : "false") << ",\n";
  j << "  \"failed_criteria\": [";
  for (std::size_t i = 0; i < failures.size(); ++i) {
    j << (i ? ", " : "") << json_string(failures[i]);
  }
  j << "],\n";
  j << "  \"duration_s\": " << num(r.duration_s) << ",\n";
  j << "  \"wall_s\": " << num(r.wall_s) << ",\n";
  j << "  \"route\": {\"length_m\": " << num(sc.route_length_m())
    << ", \"altitude_m\": " << num(sc.altitude_m)
    << ", \"learn_speed_mps\": " << num(sc.learn_speed_mps)
    << ", \"return_speed_mps\": " << num(sc.return_speed_mps)
    << ", \"return_altitude_offset_m\": " << num(sc.return_altitude_offset_m) << "},\n";
  j << "  \"world\": {\"kind\": " << json_string(sc.world.kind)
    << ", \"learn_lighting\": " << lighting_json(sc.learn_lighting)
    << ", \"return_lighting\": " << lighting_json(sc.return_lighting) << "},\n";
}

void return_json(std::ostream& j, const MissionRecord& r, const Stats& ct, const CornerSplit& split,
                 int localized, double success) {
  std::vector<double> inliers;
  for (const auto& k : r.keyframes) {
    inliers.push_back(k.inliers);
  }
  const Stats in = stats_of(inliers);
  const Stats speed = return_ground_speed(r);
  j << "  \"return\": {\"cross_track_m\": {\"rms\": " << num(ct.rms) << ", \"p95\": " << num(ct.p95)
    << ", \"max\": " << num(ct.max) << ", \"samples\": " << ct.count
    << "}, \"cross_track_corner_max_m\": " << num(split.corners.max)
    << ", \"cross_track_corner_rms_m\": " << num(split.corners.rms)
    << ", \"cross_track_straight_rms_m\": " << num(split.straights.rms)
    << ", \"cross_track_straight_max_m\": " << num(split.straights.max)
    << ", \"home_error_m\": " << num(r.home_error_m)
    << ", \"home_error_horizontal_m\": " << num(r.home_error_horizontal_m) << ", \"duration_s\": "
    << (return_duration_s(r) < 0.0 ? std::string("null") : num(return_duration_s(r)))
    << ", \"ground_speed_mps\": {\"p50\": " << num(speed.p50) << ", \"max\": " << num(speed.max)
    << "}, \"speed_set_by_s\": " << speed_limits_json(r) << "},\n";
  j << "  \"localization\": {\"keyframes\": " << r.keyframes.size()
    << ", \"localized\": " << localized << ", \"success_rate\": " << num(success)
    << ", \"inliers\": {\"median\": " << num(in.median) << ", \"p10\": " << num(in.p10)
    << "}, \"failed_stretches\": " << failed_stretches_json(r.keyframes) << "},\n";
  j << "  \"ground_link\": {\"bytes_per_s\": "
    << num(r.duration_s > 0.0 ? static_cast<double>(r.ground_bytes_out) / r.duration_s : 0.0)
    << ", \"commands_accepted\": " << r.ground_commands
    << ", \"frames_rejected\": " << r.ground_rejected << "},\n";
  j << "  \"vo\": {\"frames\": " << r.vo_frames << ", \"failures\": " << r.vo_failures << "},\n";
}

void timing_json(std::ostream& j, const MissionRecord& r) {
  const Stats pf = stats_of(r.perception_frame_ms);
  const Stats handover = stats_of(r.handover_frame_ms);
  const Stats age = stats_of(r.snapshot_age_ms);
  const Stats e2e = stats_of(r.capture_to_command_ms);
  j << "  \"timing\": {\"perception_frame_ms\": {\"p50\": " << num(pf.p50)
    << ", \"p99\": " << num(pf.p99)
    << "}, \"handover_frame_ms\": {\"p50\": " << (handover.count ? num(handover.p50) : "null")
    << ", \"p99\": " << (handover.count ? num(handover.p99) : "null")
    << ", \"max\": " << (handover.count ? num(handover.max) : "null")
    << "}, \"snapshot_age_ms\": {\"p50\": " << num(age.p50) << ", \"p99\": " << num(age.p99)
    << "}, \"capture_to_command_ms\": {\"p50\": " << num(e2e.p50) << ", \"p99\": " << num(e2e.p99)
    << ", \"max\": " << num(e2e.max) << "}, \"perception_stage_ms\": {";
  const std::pair<const char*, const std::vector<double>*> stages[] = {
      {"extraction", &r.stage_extraction_ms},
      {"stereo", &r.stage_stereo_ms},
      {"matching", &r.stage_matching_ms},
      {"estimation", &r.stage_estimation_ms},
      {"localization", &r.stage_localization_ms}};
  for (std::size_t i = 0; i < 5; ++i) {
    const Stats st = stats_of(*stages[i].second);
    j << (i ? ", " : "") << "\"" << stages[i].first
      << "\": {\"p50\": " << (st.count ? num(st.p50) : "null")
      << ", \"p99\": " << (st.count ? num(st.p99) : "null") << "}";
  }
  // Lockstep runs on simulated time, with no I/O threads: there is no wake-up and no wire.
  const auto triple = [&j](const std::optional<std::array<double, 3>>& w) {
    if (!w) {
      j << "{\"p50\": null, \"p99\": null, \"max\": null}";
    } else {
      j << "{\"p50\": " << num((*w)[0]) << ", \"p99\": " << num((*w)[1])
        << ", \"max\": " << num((*w)[2]) << "}";
    }
  };
  j << "}, \"control_wakeup_us\": ";
  triple(r.control_wakeup_us);
  j << ", \"command_to_wire_us\": ";
  triple(r.command_to_wire_us);
  j << ", \"control_rt_granted\": "
    << (!r.control_rt_granted   ? "null"
        : *r.control_rt_granted ? "true"
                                : "false");
  j << "},\n";
}

void safety_json(std::ostream& j, const Scenario& sc, const MissionRecord& r) {
  j << "  \"safety\": {\"transitions\": [";
  for (std::size_t i = 0; i < r.transitions.size(); ++i) {
    const auto& t = r.transitions[i];
    j << (i ? ",\n    " : "\n    ") << "{\"t_s\": " << num(t.t_s)
      << ", \"from\": " << json_string(t.from) << ", \"to\": " << json_string(t.to)
      << ", \"cause\": " << json_string(t.cause) << "}";
  }
  j << "]},\n";
  j << "  \"autopilot\": {\"profile\": " << json_string(sc.autopilot.profile)
    << ", \"backend\": " << json_string(sc.autopilot.backend)
    << ", \"parameters_read\": " << json_string(r.firmware_parameters)
    << ", \"parameters_refuse\": " << json_string(r.firmware_problem) << "},\n";
  j << "  \"autopilot_events\": [";
  for (std::size_t i = 0; i < r.autopilot_events.size(); ++i) {
    j << (i ? ", " : "") << json_string(r.autopilot_events[i]);
  }
  j << "],\n";
  j << "  \"faults\": [";
  for (std::size_t i = 0; i < r.faults.size(); ++i) {
    j << (i ? ",\n    " : "\n    ") << fault_json(r.faults[i]);
  }
  j << "]\n";
}

void write_trajectory_csv(const MissionRecord& r, const std::string& path) {
  std::ofstream csv(path);
  csv << "t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,trunk,leaf_x_m,leaf_y_m,leaf_z_m,leaf_qw,"
         "leaf_qx,leaf_qy,leaf_qz,localized,cmd_roll_rad,cmd_pitch_rad,cmd_yaw_rate_rad_s,"
         "cmd_climb_mps,gimbal_roll_rad,gimbal_pitch_rad,gimbal_yaw_rad,cross_track_est_m,"
         "snapshot_age_ms,state,autopilot_mode\n";
  char line[512];
  for (const auto& t : r.ticks) {
    std::snprintf(line, sizeof(line),
                  "%.3f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%llu,%.3f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f,%d,"
                  "%.4f,%.4f,%.4f,%.3f,%.4f,%.4f,%.4f,%.3f,%.1f,%s,%s\n",
                  t.t_s, t.p.x(), t.p.y(), t.p.z(), t.roll, t.pitch, t.yaw,
                  static_cast<unsigned long long>(t.trunk), t.p_leaf_in_trunk.x(),
                  t.p_leaf_in_trunk.y(), t.p_leaf_in_trunk.z(), t.q_leaf_trunk[0],
                  t.q_leaf_trunk[1], t.q_leaf_trunk[2], t.q_leaf_trunk[3], t.localized ? 1 : 0,
                  t.cmd_roll, t.cmd_pitch, t.cmd_yaw_rate, t.cmd_climb, t.gimbal_roll,
                  t.gimbal_pitch, t.gimbal_yaw, t.cross_track_estimated_m, t.snapshot_age_ms,
                  t.state.c_str(), t.autopilot_mode.c_str());
    csv << line;
  }
}

}  // namespace

std::string write_report(const Scenario& sc, const MissionRecord& r,
                         const std::vector<Container>& containers, const std::string& dir,
                         bool& pass) {
  const CrossTrack xt = cross_track(r, sc.return_altitude_offset_m);
  const Stats ct = stats_of(xt.error_m);
  const CornerSplit split = split_at_corners(xt, r, sc.route_with_home());
  int localized = 0;
  for (const auto& k : r.keyframes) {
    localized += k.localized ? 1 : 0;
  }
  const double success =
      r.keyframes.empty() ? 0.0 : static_cast<double>(localized) / r.keyframes.size();
  const std::vector<std::string> failures = failed_criteria(sc, r, ct, success);
  pass = failures.empty();

  std::ostringstream j;
  j << "{\n";
  scenario_json(j, sc, r, pass, failures);
  return_json(j, r, ct, split, localized, success);
  timing_json(j, r);
  safety_json(j, sc, r);
  j << "}\n";
  const std::string text = j.str();
  std::ofstream(dir + "/report.json") << text;
  write_trajectory_csv(r, dir + "/trajectory.csv");
  write_mission_plots(r, xt, containers, dir);
  return text;
}

}  // namespace homeward::hil
