#include "homeward/hil/lockstep_mission.hpp"

#include <sys/resource.h>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/control_config.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/control_log.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/control_rt/vehicle_state_builder.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/flightlog/flight_recorder.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/mission_judge.hpp"
#include "homeward/hil/scripted_operator.hpp"
#include "homeward/ipc/pose_msg.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/perception_core.hpp"
#include "homeward/perception/perception_log.hpp"

namespace homeward::hil {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kPhysicsStepNs = 2 * kNsPerMs;  // 500 Hz

// Teach and repeat under different light, where the scenario asks for it (lighting.return).
void relight_for_return(Bench& bench, const Scenario& sc, int64_t t) {
  if (sc.return_lighting == sc.learn_lighting) {
    return;
  }
  const Lighting& a = sc.learn_lighting;
  const Lighting& b = sc.return_lighting;
  bench.set_lighting(b);
  std::printf(
      "[%7.2f s] bench: the light changes for the return: sun azimuth %.0f -> %.0f deg, "
      "elevation %.0f -> %.0f deg, exposure %+.1f -> %+.1f EV\n",
      ns_to_seconds(t), a.sun_azimuth_deg, b.sun_azimuth_deg, a.sun_elevation_deg,
      b.sun_elevation_deg, a.exposure_ev, b.exposure_ev);
}

}  // namespace

void blacken(ipc::StereoFrame& frame) {
  // A covered lens: no light, but the sensor's read noise is still there (clipped at zero),
  // so no two black frames are the same buffer.
  uint64_t x = 0x9E3779B97F4A7C15ull ^ frame.sequence;
  for (uint32_t i = 0; i < frame.pixels(); ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    frame.left[i] = static_cast<uint8_t>((x & 0xFF) < 200 ? 0 : (x >> 8) & 3);
    frame.right[i] = static_cast<uint8_t>(((x >> 16) & 0xFF) < 200 ? 0 : (x >> 24) & 3);
  }
}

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
  // Simulated time: localization on the frame's thread keeps the mission deterministic (the
  // real-time mode runs the perception process with its localization thread).
  pc.localization_thread = false;

  // The operator uploads the route over the ground link (below): the autopilot starts empty.
  Bench bench(sc, cc.mount, false, options.out_dir + "/sitl");
  bench.set_parallel_rendering(true);
  control::ControlCore core(cc);
  drivers::AutopilotLink link(cc.autopilot);
  drivers::mavlink::Parser parser;
  drivers::GimbalLink glink(cc.gimbal);
  auto perception = std::make_unique<perception::PerceptionCore>(pc);
  // The flight logs the two processes write, here on the simulated clock.
  flightlog::FlightRecorder control_recorder(options.out_dir + "/control.ulg", "homeward-control",
                                             control::ControlLog::topics(), 0);
  control::ControlLog control_log(control_recorder);
  flightlog::FlightRecorder perception_recorder(options.out_dir + "/perception.ulg",
                                                "homeward-perception",
                                                perception::PerceptionLog::topics(), 0);
  perception::PerceptionLog perception_log(perception_recorder);
  control_recorder.start();
  perception_recorder.start();
  FaultInjector faults(sc.faults);
  faults.count_start_from_mission();
  std::signal(SIGXFSZ, SIG_IGN);  // disk_full: writes past the limit fail with EFBIG instead
  bool fsize_limited = false;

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
  std::vector<uint8_t> to_autopilot;
  // The ground link: a fresh key per run in a 0600 file (read back through the same check
  // homeward-control applies), the companion's GroundLink and the operator's GroundStation on
  // two UDP sockets on loopback.
  ScriptedOperator op(options.out_dir + "/ground.key");
  control::GroundLink ground(cc.ground, drivers::mavlink::read_signing_key_file(op.key_path()));
  drivers::UdpSocket vehicle_socket("127.0.0.1:0");
  vehicle_socket.set_peer("127.0.0.1:" + std::to_string(op.port()));
  op.set_vehicle("127.0.0.1:" + std::to_string(vehicle_socket.local_port()));
  std::vector<uint8_t> ground_out;
  bool return_sent = false;
  bool upload_started = false;
  auto relayed_mission = std::make_unique<drivers::mission::Mission>();
  std::vector<uint8_t> udp_in(4096);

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
  bool mission_flying = false;  // the autopilot reported the mission mode
  // return.control: gps, the paper's first experiment: the autopilot flies the route back under
  // GPS with the taught headings, while perception localizes against the map all the way.
  const bool gps_return = sc.return_control == "gps";
  bool returning_gps = false;
  bool at_return_altitude = false;
  int64_t mission_done_ns = -1;
  std::size_t events_seen = 0;
  int64_t next_progress = 10 * kNsPerSecond;
  MissionJudge judge(MissionJudge::Config{sc.hover_s, timeout, 10 * kNsPerSecond});
  auto finish = [&](const std::string& result, int64_t t, int64_t linger_ns) {
    judge.finish(result, t, linger_ns);
  };

  for (int64_t t = kPhysicsStepNs;; t += kPhysicsStepNs) {
    const double dt = ns_to_seconds(kPhysicsStepNs);
    faults.apply(t, bench);
    bench.step(t, dt);
    const VehicleTruth& truth = bench.vehicle().truth();

    // disk_full: the file-size limit below every segment's size makes map writes fail.
    if (faults.disk_full(t) != fsize_limited) {
      fsize_limited = !fsize_limited;
      rlimit limit{};
      getrlimit(RLIMIT_FSIZE, &limit);
      limit.rlim_cur = fsize_limited ? 4096 : limit.rlim_max;
      setrlimit(RLIMIT_FSIZE, &limit);
    }
    if (faults.map_corruption_due(t)) {
      const std::string damaged = corrupt_map_record(map_dir);
      if (!damaged.empty()) {
        std::printf("bench: map_corrupt: %s\n", damaged.c_str());
      }
    }
    if (!gps_failed && faults.gps_lost_early(t)) {
      bench.autopilot().set_gps_available(false, t);
      gps_failed = true;
    }
    const bool control_alive = !faults.control_down(t);

    // Autopilot -> companion, gimbal -> companion.
    bytes.clear();
    bench.autopilot().transmit(t, truth, bytes);
    faults.disturb_serial(t, bytes);
    if (!faults.serial_cut(t) && control_alive) {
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
    can_frame noise[1];
    const bool bus_up = !faults.can_silent(t);
    const int noise_count = faults.can_garbage(t, noise, 1);
    if (control_alive) {
      for (const auto& f : can_in) {
        if (bus_up) {
          glink.on_frame(f, t);
        }
      }
      for (int i = 0; i < noise_count; ++i) {
        glink.on_frame(noise[i], t);
      }
    }
    for (int i = 0; i < noise_count; ++i) {
      bench.gimbal_node().receive(noise[i], t);
    }
    // Companion -> autopilot, companion -> gimbal (nothing once control is dead).
    if (control_alive) {
      const std::size_t n = link.produce(t, link_out.data());
      to_autopilot.assign(link_out.begin(), link_out.begin() + static_cast<long>(n));
      faults.disturb_serial(t, to_autopilot);
      if (!faults.serial_cut(t)) {
        bench.autopilot().receive(to_autopilot.data(), to_autopilot.size(), t);
      }
      const std::size_t m = glink.produce(t, gimbal_out.data());
      for (std::size_t i = 0; bus_up && i < m; ++i) {
        bench.gimbal_node().receive(gimbal_out[i], t);
      }
    }

    // Camera and perception.
    // SITL's firmware spends 40-50 s on the pad settling its EKF before the mission: the
    // camera is switched on when the mission starts (the simulated autopilot starts it at
    // once, and its runs keep their frames from the first).
    const bool camera_on = sc.autopilot.backend == "sim" || mission_flying;
    if (t >= next_frame && !camera_on) {
      next_frame += frame_period;
    } else if (t >= next_frame) {
      next_frame += frame_period;
      if (faults.perception_restart_due(t)) {
        // A new process: VO from scratch, the map from disk.
        perception = std::make_unique<perception::PerceptionCore>(pc);
        std::printf("[%7.2f s] bench: perception restarted\n", ns_to_seconds(t));
      }
      if (!faults.camera_drop(t)) {
        if (faults.camera_freeze(t) && sequence > 0) {
          frame->t_ns = t;  // the same pixels, a new time stamp and sequence number
          frame->sequence = sequence++;
        } else {
          bench.render(t, sequence++, *frame);
        }
        if (faults.camera_black(t)) {
          blacken(*frame);
        }
      }
      if (!faults.camera_drop(t) && !faults.perception_down(t)) {
        perception->on_vehicle_state(vehicle_state);
        ipc::LocalizationSnapshot s;
        const perception::FrameReport fr = perception->process(*frame, s);
        s.publish_t_ns = t + latency;
        perception_log.on_frame(fr, s, s.publish_t_ns);
        faults.corrupt(t, s);
        if (!fr.duplicate) {
          in_flight.push_back(s);
        }
        ++rec.vo_frames;
        rec.vo_failures += fr.vo.ok ? 0 : 1;
        rec.perception_frame_ms.push_back(fr.frame_ms);
        if (!fr.duplicate) {
          rec.stage_extraction_ms.push_back(fr.vo.timing.extraction_ms());
          rec.stage_stereo_ms.push_back(fr.vo.timing.stereo_ms);
          rec.stage_matching_ms.push_back(fr.vo.timing.matching_ms);
          rec.stage_estimation_ms.push_back(fr.vo.timing.estimation_ms());
          if (fr.keyframe_localization) {
            rec.stage_localization_ms.push_back(fr.localization_ms);
          }
        }
        if (perception->phase() == ipc::Phase::kLearn && !rec.home && fr.vo.new_keyframe) {
          rec.home = truth.p_enu;
        }
        if (fr.keyframe_localization) {
          rec.keyframes.push_back(keyframe_sample(rec, ns_to_seconds(t), truth.p_enu, truth.yaw,
                                                  bench.T_world_sensor().C(), fr.localized,
                                                  fr.localization_inliers));
        }
      }
    }

    if (t < next_control) {
      continue;
    }
    next_control += control_period;
    if (!control_alive) {
      // Nothing runs in a dead control process; the bench still watches how the flight ends.
      faults.on_tick(t, out.status.safety_flags, core.state());
      faults.on_vehicle(t, truth.p_enu, truth.v_enu, bench.autopilot().mode_commands());
      const auto& events = bench.autopilot().events();
      for (; events_seen < events.size(); ++events_seen) {
        const auto& e = events[events_seen];
        std::printf("[%7.2f s] autopilot: %s\n", ns_to_seconds(e.t_ns), e.text.c_str());
        rec.autopilot_events.push_back(e.text);
        if (e.failsafe) {
          faults.on_autopilot_failsafe(t);
          finish("failsafe", t, 5 * kNsPerSecond);
        }
      }
      if (truth.landed) {
        finish(truth.touchdown_speed_mps > 1.5 ? "crash" : "failsafe", t, 0);
      }
      if (t >= timeout) {
        finish("timeout", t, 0);
      }
      if (judge.over(t)) {
        rec.duration_s = ns_to_seconds(t);
        break;
      }
      continue;
    }

    // Snapshots reach control after perception's latency.
    bool snapshot_new = false;
    while (!in_flight.empty() && in_flight.front().publish_t_ns <= t) {
      *snapshot = in_flight.front();
      in_flight.pop_front();
      snapshot_new = true;
      have_snapshot = true;
    }
    // The scripted operator, at the ground station: every command goes over the signed
    // MAVLink ground link, through real UDP sockets on loopback.
    const drivers::AutopilotTelemetry telemetry = link.telemetry(t);
    // First the route as a waypoint mission (the mission protocol to the companion, which
    // relays it to the autopilot), then MISSION_START once the autopilot has accepted it.
    // (The firmware stores a mission only once it has booted: the operator waits for the
    // vehicle armed on the pad, as a pilot's checklist has it.)
    if (!upload_started && t >= kNsPerSecond / 2 && telemetry.armed) {
      op.upload_route(bench.route_mission(), options.out_dir + "/route.waypoints", t);
      upload_started = true;
    }
    const bool autopilot_accepted = upload_started && op.autopilot_accepted(t);
    // The pilot has armed it on the pad (ArduPilot SITL: once its pre-arm checks pass).
    if (!mission_started && autopilot_accepted && telemetry.armed) {
      op.say(ipc::CommandType::kStartMission);
      mission_started = true;
    }
    if (mission_started && !mission_flying && telemetry.mode == drivers::FlightMode::kMission) {
      faults.on_mission_started(t);
      mission_flying = true;
    }
    if (mission_started && !learn_sent && telemetry.mode == drivers::FlightMode::kMission &&
        telemetry.position_enu_m[2] >= sc.altitude_m - 0.5) {
      op.say(ipc::CommandType::kLearn);
      learn_sent = true;
    }
    if (sc.return_command_at_route_end && !return_sent && bench.autopilot().mission_complete()) {
      mission_done_ns = mission_done_ns < 0 ? t : mission_done_ns;
      if (t - mission_done_ns >= kNsPerSecond) {
        op.say(ipc::CommandType::kReturn);
        return_sent = true;
      }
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
          auto* sim = dynamic_cast<SimAutopilot*>(&bench.autopilot());
          if (sim == nullptr) {
            throw std::runtime_error(
                "return.control: gps flies the route back as a new GPS mission, which the bench "
                "uploads only to its simulated autopilot (backend: sim)");
          }
          sim->restart_mission(back, sc.return_speed_mps, yaw, t);
          perception->on_command(ipc::CommandType::kReturn);
          faults.on_return_started(t);
          relight_for_return(bench, sc, t);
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
    // The ground station: what the vehicle sent, its heartbeat and its upload replies.
    if (const ipc::CommandType c = faults.operator_command_due(t); c != ipc::CommandType::kNone) {
      op.say(c);
    }
    op.tick(t, faults.operator_link_down(t));
    // The companion's end: what arrived, as homeward-control's helper thread would see it.
    std::array<ipc::OperatorCommand, 8> commands{};
    std::size_t command_count = 0;
    for (std::size_t nb; (nb = vehicle_socket.receive(udp_in.data(), udp_in.size())) > 0;) {
      if (!faults.operator_link_down(t)) {
        ground.on_bytes(udp_in.data(), nb, t);
      }
    }
    while (command_count < commands.size() && ground.take_command(commands[command_count])) {
      perception->on_command(commands[command_count].type);
      ++command_count;
    }
    // A mission from the ground on to the autopilot, as homeward-control's helper relays it.
    if (ground.take_mission(*relayed_mission)) {
      link.upload_mission(*relayed_mission, t);
    }
    if (const auto mission_result = link.take_mission_result()) {
      ground.on_mission_result(*mission_result, relayed_mission->count);
    }
    operator_heard = ground.stats().last_heard_ns;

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
    control_log.on_cycle(in, out, 0);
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
      if (tr.to == control::State::kReturn && tr.from == control::State::kLearn) {
        faults.on_return_started(t);
        relight_for_return(bench, sc, t);
      }
    }
    vehicle_state = control::make_vehicle_state(out.status, telemetry, gstate, cc.mount, t);
    for (std::size_t i = 0; i < out.transition_count; ++i) {
      ground.on_transition(out.transitions[i], t);
    }
    ground.set_status(control::GroundStatus{out.status, snapshot->phase,
                                            have_snapshot && snapshot->localized,
                                            have_snapshot ? snapshot->localization_inliers : 0});
    ground_out.clear();
    ground.produce(t, ground_out);
    if (!faults.operator_link_down(t)) {
      vehicle_socket.send(ground_out.data(), ground_out.size());
    }
    if (faults.ground_reflect(t)) {
      ground.on_bytes(ground_out.data(), ground_out.size(), t);  // a looped radio
    }
    const auto& events = bench.autopilot().events();
    for (; events_seen < events.size(); ++events_seen) {
      const auto& e = events[events_seen];
      rec.autopilot_events.push_back(std::to_string(ns_to_seconds(e.t_ns)).substr(0, 7) +
                                     " s: " + e.text);
      std::printf("[%7.2f s] autopilot: %s\n", ns_to_seconds(e.t_ns), e.text.c_str());
      if (e.failsafe && e.text.find("EKF") == std::string::npos) {
        faults.on_autopilot_failsafe(t);
        if (gps_failed && core.state() != control::State::kManual) {
          finish("failsafe", t, 3 * kNsPerSecond);
        }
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
    faults.on_tick(t, out.status.safety_flags, state);
    faults.on_vehicle(t, truth.p_enu, truth.v_enu, bench.autopilot().mode_commands());
    // The climb (or descent) to the return's altitude offset is not path following: the
    // cross-track error counts from when the vehicle first reaches that altitude.
    if (!at_return_altitude && (state == control::State::kReturn || returning_gps) &&
        std::abs(truth.p_enu.z() - (sc.altitude_m + sc.return_altitude_offset_m)) < 0.5) {
      at_return_altitude = true;
    }
    s.returning = (state == control::State::kReturn || returning_gps) && at_return_altitude;
    if (state == control::State::kLearn && !returning_gps) {
      rec.learned_path.push_back(truth.p_enu);
      rec.learned_ticks.push_back(s);
    }
    if (state == control::State::kReturn || state == control::State::kHomeHover) {
      rec.snapshot_age_ms.push_back(out.status.snapshot_age_ms);
      if (snapshot_new) {
        rec.capture_to_command_ms.push_back(out.status.capture_to_command_ms);
      }
    }
    rec.ticks.push_back(std::move(s));

    // How does it end?
    MissionJudge::Tick tick;
    tick.t_ns = t;
    tick.at_home = state == control::State::kHomeHover ||
                   (returning_gps && bench.autopilot().mission_complete());
    tick.manual_after_gps_loss = state == control::State::kManual && gps_failed;
    tick.mission_started = mission_started;
    tick.collided = bench.world().collides(truth.p_enu + Eigen::Vector3d(0, 0, 0.05));
    tick.landing = bench.autopilot().mode() == drivers::FlightMode::kLand;
    tick.landed = truth.landed;
    tick.touchdown_speed_mps = truth.touchdown_speed_mps;
    tick.p_enu = truth.p_enu;
    judge.on_tick(tick);
    if (options.progress && t >= next_progress) {
      next_progress += 10 * kNsPerSecond;
      std::printf(
          "[%7.2f s] %-10s at (%6.1f, %6.1f, %5.1f) m, %4.0f m to home on the route, "
          "%zu keyframes mapped, %.1f s wall\n",
          ns_to_seconds(t), control::to_string(state), truth.p_enu.x(), truth.p_enu.y(),
          truth.p_enu.z(), out.status.distance_to_home_m, perception->graph().vertex_count(),
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
      std::fflush(stdout);
    }
    if (judge.over(t)) {
      rec.duration_s = ns_to_seconds(t);
      break;
    }
  }

  rec.result = judge.result();
  set_home_error(rec, judge.hover_positions(), sc.return_altitude_offset_m);
  if (fsize_limited) {
    rlimit limit{};
    getrlimit(RLIMIT_FSIZE, &limit);
    limit.rlim_cur = limit.rlim_max;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  {
    // Whatever happened, the map on disk must still load whole (every record that was
    // written reads back), and nothing may have been rewritten.
    perception::PoseGraph check;
    const auto loaded = perception::MapStore::load(map_dir, check, false);
    faults.finish(rec.result, loaded.problems.empty() && check.vertex_count() > 0);
    for (const auto& p : loaded.problems) {
      std::printf("mission: map check: %s\n", p.c_str());
    }
  }
  rec.faults = faults.records();
  rec.ground_bytes_out = ground.stats().bytes_out;
  rec.ground_commands = ground.stats().commands_accepted;
  rec.ground_rejected = ground.stats().rejected;
  control_recorder.stop();
  perception_recorder.stop();
  for (const auto* r : {&control_recorder, &perception_recorder}) {
    std::printf("mission: flight log %s: %llu records, %llu dropped\n", r->path().c_str(),
                static_cast<unsigned long long>(r->written()),
                static_cast<unsigned long long>(r->dropped()));
  }
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  outcome.report_json =
      write_report(sc, rec, bench.world().containers(), options.out_dir, outcome.pass);
  return outcome;
}

}  // namespace homeward::hil
