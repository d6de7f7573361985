#include "homeward/hil/realtime_mission.hpp"

#include <sys/resource.h>
#include <Eigen/Geometry>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/transition.hpp"
#include "homeward/drivers/autopilot/autopilot_types.hpp"
#include "homeward/hil/bench_truth.hpp"
#include "homeward/hil/child_process.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/mission_judge.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/scripted_operator.hpp"
#include "homeward/hil/world.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/pose_msg.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/roudi_process.hpp"
#include "homeward/ipc/runtime.hpp"
#include "homeward/ipc/subscriber.hpp"
#include "homeward/perception/map_store.hpp"

namespace homeward::hil {

namespace fs = std::filesystem;

namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

MissionOutcome run_realtime_mission(const Scenario& sc, const MissionOptions& options) {
  if (sc.return_control != "visual") {
    throw std::runtime_error("--realtime flies visual returns only (return.control: visual)");
  }
  const auto wall0 = std::chrono::steady_clock::now();
  fs::create_directories(options.out_dir + "/logs");
  const std::string map_dir = options.out_dir + "/map";
  fs::remove_all(map_dir);
  const std::string logs = options.out_dir + "/logs/";
  const std::string bin = executable_dir();
  const std::string pty = "/tmp/homeward-mission-autopilot";
  const std::string can = "ucan:/tmp/homeward-mission-can.sock";
  std::string control_config = options.control_config;
  if (!(sc.return_lighting == sc.learn_lighting)) {
    // The bench process renders on its own clock and is not told when the return begins.
    throw std::runtime_error("scenario " + sc.name +
                             ": a change of lighting between the phases is flown in lockstep only");
  }
  if (control_config.empty()) {
    control_config = (fs::path(bin) / "../../config/control.yaml").lexically_normal().string();
    if (!fs::exists(control_config)) {
      throw std::runtime_error("no control configuration: pass --control-config");
    }
  }

  // iceoryx's runtime is a process-wide singleton that says goodbye to RouDi when the process
  // exits: RouDi must outlive it, so it is held by a static made before the runtime (statics
  // are destroyed in reverse order), and one process flies one real-time mission.
  static std::unique_ptr<ipc::RoudiProcess> roudi;
  if (roudi) {
    throw std::runtime_error("one real-time mission per process (iceoryx's runtime is global)");
  }
  ipc::RoudiOptions roudi_options;
  roudi_options.log_file = logs + "roudi.log";
  roudi_options.monitoring = false;  // fault tests stop processes on purpose
  roudi = std::make_unique<ipc::RoudiProcess>(roudi_options);
  ipc::init_runtime("homeward-mission");
  // The operator speaks only through the ground link: homeward-control serves it on loopback
  // and sends its status to the station's port; the station answers whoever sent.
  ScriptedOperator op(options.out_dir + "/ground.key");
  ipc::Subscriber<BenchTruth> truths(topics::kBenchTruth,
                                     ipc::SubscriberOptions{.queue_capacity = 256});
  ipc::Subscriber<ipc::ControlStatus> statuses(ipc::topics::kControlStatus,
                                               ipc::SubscriberOptions{.queue_capacity = 64});
  ipc::Subscriber<ipc::LocalizationSnapshot> snapshots(
      ipc::topics::kLocalizationSnapshot, ipc::SubscriberOptions{.queue_capacity = 64});

  // The bench plays hardware: its renderer must not take the CPU from the software under test
  // (a real camera renders nothing on the companion), so it runs niced.
  std::vector<std::string> hil_args = {"/usr/bin/nice",
                                       "-n",
                                       "10",
                                       bin + "/homeward-hil",
                                       "--scenario",
                                       options.scenario_path,
                                       "--pty-link",
                                       pty,
                                       "--can",
                                       can,
                                       "--control-config",
                                       control_config,
                                       "--mission-from-operator",
                                       "--no-file-faults"};
  // The scenario's faults as the runner has them (the fault matrix adds its entry to the base
  // file's), so that the bench injects the same ones.
  for (const auto& f : sc.faults) {
    hil_args.push_back("--fault");
    hil_args.push_back(f.type + "," + f.after + "," + number(f.at_s) + "," + number(f.duration_s) +
                       "," + number(f.magnitude));
  }
  ChildProcess hil(hil_args, logs + "hil.log");
  for (int i = 0; i < 500 && !fs::exists(pty); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!fs::exists(pty)) {
    throw std::runtime_error("homeward-hil did not open its autopilot port (see " + logs +
                             "hil.log)");
  }
  ChildProcess perception({bin + "/homeward-perception", "--map", map_dir, "--flight-log", logs},
                          logs + "perception.log");
  // A bench, not a vehicle: it flies where the user may not have SCHED_FIFO (the report carries
  // the loop's wake-up figures and whether real time was granted).
  // clang-format off
  ChildProcess control({bin + "/homeward-control", "--allow-non-rt", "--flight-log", logs,
                        "--config", control_config, "--serial", pty, "--can", can,
                        "--return-speed", number(sc.return_speed_mps),
                        "--altitude-offset", number(sc.return_altitude_offset_m),
                        "--profile", sc.autopilot.profile, "--ground-key", op.key_path(),
                        "--ground-bind", "127.0.0.1:0",
                        "--ground-peer", "127.0.0.1:" + std::to_string(op.port())},
                       logs + "control.log");
  // clang-format on

  const World world(sc.world, sc.learn_lighting, sc.world_seed_value(), sc.route_with_home());
  // The runner's copy of the faults: it injects the process-level ones (kill, stall, stress,
  // the map's disk) and times every fault's detection and action from control's status. The
  // bench injects the rest into the simulated devices.
  FaultInjector faults(sc.faults);
  std::unique_ptr<ChildProcess> restarted_perception;
  std::unique_ptr<ChildProcess> stress;
  bool stalled = false, killed = false, control_killed = false, fsize_limited = false;
  bool return_seen = false;
  double last_e2e = -1.0;
  MissionOutcome outcome;
  MissionRecord& rec = outcome.record;
  rec.mode = "realtime";
  BenchTruth truth;
  bool have_truth = false;
  ipc::ControlStatus status;
  bool have_status = false;
  ipc::LocalizationSnapshot snap;
  bool have_snapshot = false;
  int64_t last_transition_ns = 0;
  int64_t timed_transition_ns = 0;
  std::vector<std::pair<int64_t, ipc::ControlState>> safety_transitions;  // monotonic ns
  const int64_t start = monotonic_now_ns();
  const int64_t timeout = seconds_to_ns(sc.effective_timeout_s());
  bool mission_started = false, learn_sent = false, gps_failed = false;
  int64_t next_progress = 10 * kNsPerSecond;
  MissionJudge judge(MissionJudge::Config{sc.hover_s, timeout, 12 * kNsPerSecond});
  auto finish = [&](const std::string& result, int64_t t, int64_t linger) {
    judge.finish(result, t, linger);
  };
  bool upload_started = false;

  for (int64_t next = start;; next += 20 * kNsPerMs) {
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
        std::chrono::nanoseconds(next)));  // steady_clock is CLOCK_MONOTONIC on Linux
    const int64_t now = monotonic_now_ns();
    const int64_t t = now - start;
    for (ChildProcess* p : {&hil, &perception, &control}) {
      const bool expected = (p == &perception && (killed || restarted_perception)) ||
                            (p == &control && control_killed);
      if (!expected && !p->running() && !judge.decided()) {
        std::printf("[%7.2f s] mission: %s exited (%d); see %s%s.log\n", ns_to_seconds(t),
                    p->name().c_str(), p->exit_code(), logs.c_str(), p->name().c_str());
        finish("failsafe", t, 0);
      }
    }
    while (statuses.take([&](const ipc::ControlStatus& s) { status = s; })) {
      have_status = true;
      if (status.last_transition_t_ns != 0 && status.last_transition_t_ns != last_transition_ns) {
        last_transition_ns = status.last_transition_t_ns;
        if (status.state == ipc::ControlState::kHold ||
            status.state == ipc::ControlState::kManual) {
          safety_transitions.emplace_back(status.last_transition_t_ns, status.state);
        }
        const auto cause = static_cast<control::Cause>(status.last_transition_cause);
        rec.transitions.push_back(
            TransitionRecord{ns_to_seconds(status.last_transition_t_ns - start),
                             control::to_string(status.previous_state),
                             control::to_string(status.state), control::to_string(cause)});
        std::printf("[%7.2f s] control: %s -> %s: %s\n",
                    ns_to_seconds(status.last_transition_t_ns - start),
                    control::to_string(status.previous_state), control::to_string(status.state),
                    control::to_string(cause));
      }
      rec.control_rt_granted = status.rt_granted != 0;
      if (status.wakeup_max_us > 0) {
        rec.control_wakeup_us = std::array<double, 3>{static_cast<double>(status.wakeup_p50_us),
                                                      static_cast<double>(status.wakeup_p99_us),
                                                      static_cast<double>(status.wakeup_max_us)};
      }
    }
    const bool returning = have_status && status.state == ipc::ControlState::kReturn;
    while (snapshots.take([&](const ipc::LocalizationSnapshot& s) {
      snap = s;
      have_snapshot = true;
      ++rec.vo_frames;
      rec.vo_failures += s.vo_ok ? 0 : 1;
      rec.perception_frame_ms.push_back(static_cast<double>(s.publish_t_ns - s.image_t_ns) / 1e6);
      if (s.phase == ipc::Phase::kLearn && !rec.home && have_truth) {
        rec.home = Eigen::Vector3d(truth.p_enu[0], truth.p_enu[1], truth.p_enu[2]);
      }
      if (s.localization_attempt != 0 && have_truth) {
        const Eigen::Quaterniond q(truth.q_world_sensor[0], truth.q_world_sensor[1],
                                   truth.q_world_sensor[2], truth.q_world_sensor[3]);
        rec.keyframes.push_back(keyframe_sample(
            rec, ns_to_seconds(t), Eigen::Vector3d(truth.p_enu[0], truth.p_enu[1], truth.p_enu[2]),
            truth.rpy[2], q.toRotationMatrix(), s.localization_attempt == 1,
            static_cast<int>(s.localization_inliers)));
      }
    })) {
    }
    while (truths.take([&](const BenchTruth& b) {
      truth = b;
      have_truth = true;
      for (int i = 0; i < b.event_count; ++i) {
        rec.autopilot_events.push_back(std::string(b.events[i]));
        faults.on_autopilot_event(b.events[i], b.t_ns - b.start_ns);
        if (b.event_failsafe[i] && std::string(b.events[i]).find("EKF") == std::string::npos) {
          faults.on_autopilot_failsafe(b.t_ns - b.start_ns);
          if (gps_failed && status.state != ipc::ControlState::kManual) {
            finish("failsafe", t, 3 * kNsPerSecond);
          }
        }
      }
      TickSample s;
      s.t_s = ns_to_seconds(b.t_ns - start);
      s.p = Eigen::Vector3d(b.p_enu[0], b.p_enu[1], b.p_enu[2]);
      s.roll = b.rpy[0];
      s.pitch = b.rpy[1];
      s.yaw = b.rpy[2];
      s.C_world_sensor = Eigen::Quaterniond(b.q_world_sensor[0], b.q_world_sensor[1],
                                            b.q_world_sensor[2], b.q_world_sensor[3])
                             .toRotationMatrix();
      if (have_snapshot) {
        const Transform T = ipc::from_msg(snap.T_leaf_trunk);
        s.trunk = snap.trunk_vertex_id;
        s.p_leaf_in_trunk = T.inverse().r();
        const Eigen::Quaterniond q = T.quaternion();
        s.q_leaf_trunk = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
        s.localized = snap.localized;
      }
      s.gimbal_roll = b.gimbal_joints[0];
      s.gimbal_pitch = b.gimbal_joints[1];
      s.gimbal_yaw = b.gimbal_joints[2];
      s.autopilot_mode = drivers::to_string(static_cast<drivers::FlightMode>(b.autopilot_mode));
      if (have_status) {
        s.cmd_roll = status.cmd_roll_rad;
        s.cmd_pitch = status.cmd_pitch_rad;
        s.cmd_yaw_rate = status.cmd_yaw_rate_rad_s;
        s.cmd_climb = status.cmd_climb_rate_mps;
        s.cross_track_estimated_m = status.cross_track_m;
        s.snapshot_age_ms = status.snapshot_age_ms;
        s.state = control::to_string(status.state);
      } else {
        s.state = "IDLE";
      }
      s.returning = returning;
      if (have_status && status.state == ipc::ControlState::kLearn) {
        rec.learned_path.push_back(s.p);
        rec.learned_ticks.push_back(s);
      }
      rec.ticks.push_back(std::move(s));
    })) {
    }
    if (returning || (have_status && status.state == ipc::ControlState::kHomeHover)) {
      rec.snapshot_age_ms.push_back(status.snapshot_age_ms);
      if (status.capture_to_command_ms != last_e2e) {
        last_e2e = status.capture_to_command_ms;
        rec.capture_to_command_ms.push_back(last_e2e);
      }
    }
    gps_failed = have_truth && !truth.gps_ok;

    // Process-level faults, on the bench's clock.
    if (have_truth) {
      const int64_t tb = now - truth.start_ns;
      if (have_status) {
        if (status.state == ipc::ControlState::kReturn && !return_seen) {
          return_seen = true;
          faults.on_return_started(tb);
        }
        // Detection and action on control's own clock: the transition's exact time, and the
        // status's cycle time for flags (ControlStatus comes at 10 Hz, so a flag is timed to
        // within 100 ms late; a transition exactly).
        if (last_transition_ns != timed_transition_ns) {
          timed_transition_ns = last_transition_ns;
          faults.on_tick(last_transition_ns - truth.start_ns, status.safety_flags, status.state);
        }
        faults.on_tick(std::max(status.t_ns - truth.start_ns, timed_transition_ns - truth.start_ns),
                       status.safety_flags, status.state);
        // Also on the runner's clock, which goes on when control's status stops (control_kill).
        faults.on_tick(tb, status.safety_flags, status.state);
        if (have_truth) {
          faults.on_vehicle(tb, Eigen::Vector3d(truth.p_enu[0], truth.p_enu[1], truth.p_enu[2]),
                            Eigen::Vector3d(truth.v_enu[0], truth.v_enu[1], truth.v_enu[2]),
                            truth.mode_commands);
        }
      }
      ChildProcess& live = restarted_perception ? *restarted_perception : perception;
      if (faults.perception_down(tb)) {
        const bool kill_now = !killed && !stalled;
        if (kill_now) {
          bool is_kill = false;
          for (const auto& f : sc.faults) {
            is_kill = is_kill || f.type == "perception_kill" || f.type == "perception_kill_learn";
          }
          live.signal(is_kill ? SIGKILL : SIGSTOP);
          (is_kill ? killed : stalled) = true;
          std::printf("[%7.2f s] mission: perception %s\n", ns_to_seconds(t),
                      is_kill ? "killed" : "stopped");
        }
      } else if (stalled) {
        live.signal(SIGCONT);
        stalled = false;
      }
      if (killed && faults.perception_restart_due(tb)) {
        restarted_perception = std::make_unique<ChildProcess>(
            std::vector<std::string>{bin + "/homeward-perception", "--map", map_dir},
            logs + "perception-restarted.log");
        killed = false;
        std::printf("[%7.2f s] mission: perception restarted\n", ns_to_seconds(t));
      }
      if (faults.control_down(tb) && !control_killed) {
        control.signal(SIGKILL);
        control_killed = true;
        std::printf("[%7.2f s] mission: control killed\n", ns_to_seconds(t));
      }
      if (faults.disk_full(tb) != fsize_limited) {
        fsize_limited = !fsize_limited;
        const rlimit limit{fsize_limited ? 4096u : RLIM_INFINITY, RLIM_INFINITY};
        prlimit(live.pid(), RLIMIT_FSIZE, &limit, nullptr);
      }
      if (faults.map_corruption_due(tb)) {
        corrupt_map_record(map_dir);
      }
      for (const auto& f : sc.faults) {
        if (f.type == "cpu_stress" && !stress && tb >= seconds_to_ns(f.at_s) &&
            f.after == "start") {
          stress = std::make_unique<ChildProcess>(
              std::vector<std::string>{"/usr/bin/stress-ng", "--cpu", "0", "--timeout",
                                       number(std::max(1.0, f.duration_s)) + "s"},
              logs + "stress-ng.log");
          std::printf("[%7.2f s] mission: stress-ng on every core\n", ns_to_seconds(t));
        }
      }
    }

    // The scripted operator, at the ground station: the route goes up as a waypoint mission
    // once the companion is heard, MISSION_START once the autopilot has accepted it.
    // The radio link's loss (operator_link_loss) is the runner's to play: the station's
    // datagrams neither go nor come while it lasts.
    if (have_truth) {
      if (const ipc::CommandType c = faults.operator_command_due(now - truth.start_ns);
          c != ipc::CommandType::kNone) {
        op.say(c);
      }
    }
    op.tick(t, have_truth && faults.operator_link_down(now - truth.start_ns));
    if (!upload_started && op.station().vehicle().heard && t >= 2 * kNsPerSecond) {
      op.upload_route(mission_for_scenario(sc), options.out_dir + "/route.waypoints", t);
      upload_started = true;
    }
    if (!mission_started && upload_started && op.autopilot_accepted(t) && have_truth) {
      op.say(ipc::CommandType::kStartMission);
      mission_started = true;
    }
    if (mission_started && !learn_sent && have_truth &&
        truth.autopilot_mode == static_cast<uint8_t>(drivers::FlightMode::kMission) &&
        truth.p_enu[2] >= sc.altitude_m - 0.5) {
      op.say(ipc::CommandType::kLearn);
      learn_sent = true;
    }

    // How it ends.
    const Eigen::Vector3d p(truth.p_enu[0], truth.p_enu[1], truth.p_enu[2]);
    MissionJudge::Tick tick;
    tick.t_ns = t;
    tick.at_home = have_status && status.state == ipc::ControlState::kHomeHover;
    tick.manual_after_gps_loss =
        have_status && status.state == ipc::ControlState::kManual && gps_failed;
    tick.mission_started = mission_started;
    tick.collided = truth.collided;
    tick.landing = truth.autopilot_mode == static_cast<uint8_t>(drivers::FlightMode::kLand);
    tick.landed = truth.landed;
    tick.touchdown_speed_mps = truth.touchdown_speed_mps;
    tick.p_enu = p;
    judge.on_tick(tick);
    if (options.progress && t >= next_progress) {
      next_progress += 10 * kNsPerSecond;
      std::printf(
          "[%7.2f s] %-10s at (%6.1f, %6.1f, %5.1f) m, %4.0f m to home on the route, "
          "wake-up p99 %u us\n",
          ns_to_seconds(t), have_status ? control::to_string(status.state) : "-", p.x(), p.y(),
          p.z(), status.distance_to_home_m, status.wakeup_p99_us);
      std::fflush(stdout);
    }
    if (judge.over(t)) {
      rec.duration_s = ns_to_seconds(t);
      break;
    }
  }
  control.stop();
  perception.stop();
  hil.stop();
  // The ground link as the station saw it: what came down the radio, what was acknowledged,
  // and vehicle frames that failed signing (the companion's own counts stay in its process).
  rec.ground_bytes_out = op.station().vehicle().bytes_in;
  rec.ground_commands = op.commands_accepted();
  rec.ground_rejected = op.station().vehicle().rejected;
  rec.result = judge.result();
  set_home_error(rec, judge.hover_positions(), sc.return_altitude_offset_m);
  perception::PoseGraph check;
  const auto loaded = perception::MapStore::load(map_dir, check, false);
  faults.finish(rec.result, loaded.problems.empty() && check.vertex_count() > 0);
  rec.faults = faults.records();
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  outcome.report_json = write_report(sc, rec, world.containers(), options.out_dir, outcome.pass);
  return outcome;
}

}  // namespace homeward::hil
