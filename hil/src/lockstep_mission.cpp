#include "homeward/hil/lockstep_mission.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/vehicle_state_builder.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/perception_core.hpp"

namespace homeward::hil {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kPhysicsStepNs = 2 * kNsPerMs;  // 500 Hz

double angle_between_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd aa(a.transpose() * b);
  return std::abs(aa.angle()) * 180.0 / M_PI;
}

}  // namespace

MissionOutcome run_lockstep_mission(const Scenario& sc, const MissionOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  fs::create_directories(options.out_dir);
  const std::string map_dir = options.out_dir + "/map";
  fs::remove_all(map_dir);

  control::ControlConfig cc = options.control_config.empty()
                                  ? control::ControlConfig{}
                                  : control::load_control_config(options.control_config);
  cc.follower.speed_mps = sc.return_speed_mps;
  cc.follower.altitude_offset_m = sc.return_altitude_offset_m;
  cc.autopilot.profile = sc.autopilot.profile == "px4" ? drivers::AutopilotProfile::kPx4
                                                       : drivers::AutopilotProfile::kArduPilot;
  perception::PerceptionConfig pc;
  pc.map_dir = map_dir;

  Bench bench(sc, cc.mount);
  bench.set_parallel_rendering(true);
  control::ControlCore core(cc);
  drivers::AutopilotLink link(cc.autopilot);
  drivers::mavlink::Parser parser;
  drivers::GimbalLink glink(cc.gimbal);
  perception::PerceptionCore perception(pc);
  FaultInjector faults(sc.faults);

  auto frame = std::make_unique<ipc::StereoFrame>();
  std::deque<ipc::LocalizationSnapshot> in_flight;
  auto snapshot = std::make_unique<ipc::LocalizationSnapshot>();
  bool have_snapshot = false;
  ipc::VehicleState vehicle_state;
  control::ControlOutputs out;
  std::vector<uint8_t> bytes;
  std::vector<can_frame> can_in;
  std::array<uint8_t, drivers::AutopilotLink::kOutputCapacity> link_out{};
  std::array<can_frame, drivers::GimbalLink::kMaxFramesOut> gimbal_out{};

  MissionOutcome outcome;
  MissionRecord& rec = outcome.record;
  const int64_t frame_period = static_cast<int64_t>(1e9 / sc.camera.rate_hz);
  const int64_t control_period = static_cast<int64_t>(1e9 / cc.rt.rate_hz);
  const int64_t latency = static_cast<int64_t>(sc.perception_latency_ms * 1e6);
  const int64_t timeout = seconds_to_ns(sc.effective_timeout_s());
  int64_t next_frame = frame_period, next_control = control_period;
  int64_t operator_heard = 0;
  uint64_t sequence = 0;
  bool mission_started = false, learn_sent = false, gps_failed = false;
  // return.control: gps, the paper's first experiment: the autopilot flies the route back under
  // GPS with the taught headings, while perception localises against the map all the way.
  const bool gps_return = sc.return_control == "gps";
  bool returning_gps = false;
  int64_t mission_done_ns = -1, home_since = -1, end_at = -1;
  std::size_t events_seen = 0;
  std::vector<Eigen::Vector3d> hover_positions;
  int64_t next_progress = 10 * kNsPerSecond;

  auto finish = [&](const std::string& result, int64_t t, int64_t linger_ns) {
    if (end_at < 0) {
      rec.result = result;
      end_at = t + linger_ns;
    }
  };

  for (int64_t t = kPhysicsStepNs;; t += kPhysicsStepNs) {
    const double dt = ns_to_seconds(kPhysicsStepNs);
    faults.apply(t, bench);
    bench.step(t, dt);
    const VehicleTruth& truth = bench.vehicle().truth();

    // Autopilot -> companion, gimbal -> companion.
    bytes.clear();
    bench.autopilot().transmit(t, truth, bytes);
    if (!faults.autopilot_link_down(t)) {
      for (std::size_t off = 0; off < bytes.size();) {
        off += parser.push(bytes.data() + off, bytes.size() - off);
        drivers::mavlink::Frame f;
        while (parser.next(f)) {
          link.on_frame(f, t);
        }
      }
    }
    can_in.clear();
    bench.gimbal_node().transmit(t, can_in);
    for (const auto& f : can_in) {
      glink.on_frame(f, t);
    }
    // Companion -> autopilot, companion -> gimbal.
    const std::size_t n = link.produce(t, link_out.data());
    if (!faults.autopilot_link_down(t)) {
      bench.autopilot().receive(link_out.data(), n, t);
    }
    const std::size_t m = glink.produce(t, gimbal_out.data());
    for (std::size_t i = 0; i < m; ++i) {
      bench.gimbal_node().receive(gimbal_out[i], t);
    }

    // Camera and perception.
    if (t >= next_frame) {
      next_frame += frame_period;
      if (!faults.camera_down(t)) {
        bench.render(t, sequence++, *frame);
        perception.on_vehicle_state(vehicle_state);
        ipc::LocalizationSnapshot s;
        const perception::FrameReport fr = perception.process(*frame, s);
        s.publish_t_ns = t + latency + static_cast<int64_t>(faults.extra_latency_ms(t) * 1e6);
        faults.corrupt(t, s);
        in_flight.push_back(s);
        ++rec.vo_frames;
        rec.vo_failures += fr.vo.ok ? 0 : 1;
        rec.perception_frame_ms.push_back(fr.frame_ms);
        if (perception.phase() == ipc::Phase::kLearn && !rec.home && fr.vo.new_keyframe) {
          rec.home = truth.p_enu;
        }
        if (fr.keyframe_localisation) {
          KeyframeSample k;
          k.t_s = ns_to_seconds(t);
          k.p = truth.p_enu;
          k.localised = fr.localised;
          k.inliers = fr.localisation_inliers;
          // The taught pose nearest to here.
          const TickSample* nearest = nullptr;
          double best = 1e18;
          for (const auto& l : rec.learned_ticks) {
            const double d = (l.p - truth.p_enu).head<2>().squaredNorm();
            if (d < best) {
              best = d;
              nearest = &l;
            }
          }
          if (nearest != nullptr) {
            k.camera_error_deg =
                angle_between_deg(nearest->C_world_sensor, bench.T_world_sensor().C());
            k.vehicle_error_deg =
                std::abs(std::remainder(truth.yaw - nearest->yaw, 2.0 * M_PI)) * 180.0 / M_PI;
          }
          rec.keyframes.push_back(k);
        }
      }
    }

    if (t < next_control) {
      continue;
    }
    next_control += control_period;

    // Snapshots reach control after perception's latency.
    bool snapshot_new = false;
    while (!in_flight.empty() && in_flight.front().publish_t_ns <= t) {
      *snapshot = in_flight.front();
      in_flight.pop_front();
      snapshot_new = true;
      have_snapshot = true;
    }
    // The scripted operator.
    std::array<ipc::OperatorCommand, 2> commands{};
    std::size_t command_count = 0;
    const drivers::AutopilotTelemetry telemetry = link.telemetry(t);
    if (!mission_started && t >= 2 * kNsPerSecond) {
      commands[command_count++].type = ipc::CommandType::kStartMission;
      mission_started = true;
    }
    if (mission_started && !learn_sent && telemetry.mode == drivers::FlightMode::kMission &&
        telemetry.position_enu_m[2] >= sc.altitude_m - 0.5) {
      commands[command_count++].type = ipc::CommandType::kLearn;
      learn_sent = true;
    }
    if (gps_return) {
      if (!returning_gps && bench.autopilot().mission_complete()) {
        if (mission_done_ns < 0) {
          mission_done_ns = t;
        }
        if (t - mission_done_ns >= kNsPerSecond) {
          std::vector<Eigen::Vector3d> back;
          std::vector<double> yaw;
          const double z = sc.altitude_m + sc.return_altitude_offset_m;
          std::vector<Eigen::Vector2d> route = sc.waypoints;
          for (auto it = route.rbegin(); it != route.rend(); ++it) {
            back.emplace_back(it->x(), it->y(), z);
          }
          for (std::size_t i = 0; i + 1 < back.size(); ++i) {
            const Eigen::Vector3d d = back[i] - back[i + 1];  // the taught direction of the leg
            yaw.push_back(std::atan2(d.y(), d.x()));
          }
          bench.autopilot().restart_mission(back, sc.return_speed_mps, yaw, t);
          perception.on_command(ipc::CommandType::kReturn);
          returning_gps = true;
          std::printf("[%7.2f s] bench: GPS return started (return.control: gps)\n",
                      ns_to_seconds(t));
        }
      }
    } else if (!gps_failed) {
      if (sc.gps_failure_at_route_end && bench.autopilot().mission_complete()) {
        if (mission_done_ns < 0) {
          mission_done_ns = t;
        }
        if (t - mission_done_ns >= kNsPerSecond) {
          bench.autopilot().set_gps_available(false, t);
          gps_failed = true;
        }
      } else if (!sc.gps_failure_at_route_end && sc.gps_failure_at_s >= 0.0 &&
                 t >= seconds_to_ns(sc.gps_failure_at_s)) {
        bench.autopilot().set_gps_available(false, t);
        gps_failed = true;
      }
    }
    for (std::size_t i = 0; i < command_count; ++i) {
      commands[i].t_ns = t;
      perception.on_command(commands[i].type);
      operator_heard = t;
    }

    const drivers::GimbalState gstate = glink.state(t);
    drivers::ModeResult result;
    const bool have_result = link.take_mode_result(result);
    control::ControlInputs in;
    in.now_ns = t;
    in.snapshot = have_snapshot ? snapshot.get() : nullptr;
    in.snapshot_new = snapshot_new;
    in.autopilot = &telemetry;
    in.gimbal = &gstate;
    in.commands = commands.data();
    in.command_count = command_count;
    in.operator_heard_ns = operator_heard;
    in.mode_result = have_result ? &result : nullptr;
    core.step(in, out);
    if (out.send_setpoint) {
      link.set_setpoint(out.setpoint);
    }
    if (out.request_mode) {
      link.request_mode(out.mode, t);
    }
    if (out.send_gimbal) {
      glink.set_command(out.gimbal);
    }
    for (std::size_t i = 0; i < out.transition_count; ++i) {
      const auto& tr = out.transitions[i];
      rec.transitions.push_back(
          TransitionRecord{ns_to_seconds(tr.t_ns), control::to_string(tr.from),
                           control::to_string(tr.to), control::to_string(tr.cause)});
      std::printf("[%7.2f s] control: %s -> %s: %s\n", ns_to_seconds(tr.t_ns),
                  control::to_string(tr.from), control::to_string(tr.to),
                  control::to_string(tr.cause));
      faults.on_transition(tr, t);
    }
    vehicle_state = control::make_vehicle_state(out.status, telemetry, gstate, cc.mount, t);
    const auto& events = bench.autopilot().events();
    for (; events_seen < events.size(); ++events_seen) {
      const auto& e = events[events_seen];
      rec.autopilot_events.push_back(std::to_string(ns_to_seconds(e.t_ns)).substr(0, 7) +
                                     " s: " + e.text);
      std::printf("[%7.2f s] autopilot: %s\n", ns_to_seconds(e.t_ns), e.text.c_str());
      if (e.failsafe && gps_failed && core.state() != control::State::kManual &&
          e.text.find("EKF") == std::string::npos) {
        finish("failsafe", t, 3 * kNsPerSecond);
      }
    }

    // Record the tick.
    TickSample s;
    s.t_s = ns_to_seconds(t);
    s.p = truth.p_enu;
    s.roll = truth.roll;
    s.pitch = truth.pitch;
    s.yaw = truth.yaw;
    s.C_world_sensor = bench.T_world_sensor().C();
    if (have_snapshot) {
      const Transform T_leaf_trunk = ipc::from_msg(snapshot->T_leaf_trunk);
      s.trunk = snapshot->trunk_vertex_id;
      s.p_leaf_in_trunk = T_leaf_trunk.inverse().r();
      const Eigen::Quaterniond q = T_leaf_trunk.quaternion();
      s.q_leaf_trunk = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
      s.localized = snapshot->localized;
    }
    s.cmd_roll = out.status.cmd_roll_rad;
    s.cmd_pitch = out.status.cmd_pitch_rad;
    s.cmd_yaw_rate = out.status.cmd_yaw_rate_rad_s;
    s.cmd_climb = out.status.cmd_climb_rate_mps;
    s.gimbal_roll = bench.gimbal().joints().roll;
    s.gimbal_pitch = bench.gimbal().joints().pitch;
    s.gimbal_yaw = bench.gimbal().joints().yaw;
    s.cross_track_estimated_m = out.status.cross_track_m;
    s.state = control::to_string(core.state());
    s.autopilot_mode = drivers::to_string(bench.autopilot().mode());
    s.snapshot_age_ms = out.status.snapshot_age_ms;
    const control::State state = core.state();
    s.returning = state == control::State::kReturn || returning_gps;
    if (state == control::State::kLearn && !returning_gps) {
      rec.learned_path.push_back(truth.p_enu);
      rec.learned_ticks.push_back(s);
    }
    if (state == control::State::kReturn || state == control::State::kHomeHover) {
      rec.snapshot_age_ms.push_back(out.status.snapshot_age_ms);
    }
    rec.ticks.push_back(std::move(s));

    // How does it end?
    const bool at_home = state == control::State::kHomeHover ||
                         (returning_gps && bench.autopilot().mission_complete());
    if (at_home) {
      if (home_since < 0) {
        home_since = t;
      }
      if (t - home_since >= seconds_to_ns(sc.hover_s - 2.0)) {
        hover_positions.push_back(truth.p_enu);
      }
      if (t - home_since >= seconds_to_ns(sc.hover_s)) {
        finish("home", t, 0);
      }
    } else {
      home_since = -1;
      hover_positions.clear();
    }
    if (state == control::State::kManual && gps_failed) {
      finish("manual", t, 3 * kNsPerSecond);
    }
    const bool airborne_expected = mission_started && t > 10 * kNsPerSecond;
    if (bench.world().collides(truth.p_enu + Eigen::Vector3d(0, 0, 0.05)) && airborne_expected &&
        bench.autopilot().mode() != drivers::FlightMode::kLand) {
      finish("crash", t, 0);
    }
    if (truth.landed && airborne_expected &&
        bench.autopilot().mode() == drivers::FlightMode::kLand && end_at < 0) {
      finish(truth.touchdown_speed_mps > 1.5 ? "crash" : "failsafe", t, 0);
    }
    if (t >= timeout) {
      finish("timeout", t, 0);
    }
    if (options.progress && t >= next_progress) {
      next_progress += 10 * kNsPerSecond;
      std::printf(
          "[%7.2f s] %-10s at (%6.1f, %6.1f, %5.1f) m, %4.0f m to home on the route, "
          "%zu keyframes mapped, %.1f s wall\n",
          ns_to_seconds(t), control::to_string(state), truth.p_enu.x(), truth.p_enu.y(),
          truth.p_enu.z(), out.status.distance_to_home_m, perception.graph().vertex_count(),
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
      std::fflush(stdout);
    }
    if (end_at >= 0 && t >= end_at) {
      rec.duration_s = ns_to_seconds(t);
      break;
    }
  }

  if (rec.home && !hover_positions.empty()) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : hover_positions) {
      mean += p;
    }
    mean /= static_cast<double>(hover_positions.size());
    const Eigen::Vector3d home = *rec.home + Eigen::Vector3d(0, 0, sc.return_altitude_offset_m);
    rec.home_error_m = (mean - home).norm();
    rec.home_error_horizontal_m = (mean - home).head<2>().norm();
  }
  if (!sc.faults.empty()) {
    // Whatever happened, the map on disk must still load whole.
    perception::PoseGraph check;
    const auto loaded = perception::MapStore::load(map_dir, check, false);
    faults.set_map_intact(loaded.problems.empty() && check.vertex_count() > 0);
  }
  rec.faults = faults.records();
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  outcome.report_json =
      write_report(sc, rec, bench.world().containers(), options.out_dir, outcome.pass);
  return outcome;
}

}  // namespace homeward::hil
