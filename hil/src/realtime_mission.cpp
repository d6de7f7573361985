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
#include "homeward/hil/mission_recording.hpp"
#include "homeward/hil/operator_script.hpp"
#include "homeward/hil/scripted_operator.hpp"
#include "homeward/hil/world.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/roudi_process.hpp"
#include "homeward/ipc/runtime.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::hil {

namespace fs = std::filesystem;

namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

Eigen::Vector3d vec3(const double (&v)[3]) { return Eigen::Vector3d(v[0], v[1], v[2]); }

Eigen::Matrix3d rotation(const double (&q)[4]) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
}

// iceoryx's runtime is a process-wide singleton that says goodbye to RouDi when the process
// exits: RouDi must outlive it, so it is held by a static made before the runtime (statics are
// destroyed in reverse order), and one process flies one real-time mission.
ipc::RoudiProcess& start_roudi_and_runtime(const std::string& log_file) {
  static std::unique_ptr<ipc::RoudiProcess> roudi;
  if (roudi) {
    throw std::runtime_error("one real-time mission per process (iceoryx's runtime is global)");
  }
  ipc::RoudiOptions roudi_options;
  roudi_options.log_file = log_file;
  roudi_options.monitoring = false;  // fault tests stop processes on purpose
  roudi = std::make_unique<ipc::RoudiProcess>(roudi_options);
  ipc::init_runtime("homeward-mission");
  return *roudi;
}

// One real-time mission: the runner starts RouDi and the three processes, then every 20 ms
// takes what they published (control's status, perception's snapshots, the bench's truth),
// injects the process-level faults, plays the operator over the ground link and judges.
class RealtimeMission {
 public:
  RealtimeMission(const Scenario& sc, const MissionOptions& options);
  MissionOutcome run();

 private:
  static std::string resolve_control_config(const Scenario& sc, const MissionOptions& options,
                                            const std::string& bin);
  void start_processes();
  std::vector<std::string> bench_arguments() const;
  void watch_processes(int64_t t);
  void take_statuses();
  void take_snapshots(int64_t t);
  void take_truths(int64_t t);
  void on_truth(const BenchTruth& b);
  void time_faults(int64_t tb);
  void inject_process_faults(int64_t tb, int64_t t);
  void fault_perception(int64_t tb, int64_t t);
  void kill_control(int64_t tb, int64_t t);
  void kill_roudi(int64_t tb, int64_t t);
  void fill_map_disk(int64_t tb);
  void start_cpu_stress(int64_t tb, int64_t t);
  void play_operator(int64_t now, int64_t t);
  void judge_tick(int64_t t);
  void print_progress(int64_t t);
  MissionOutcome conclude();
  bool have_state(ipc::ControlState state) const { return have_status_ && status_.state == state; }
  /// The perception process now flying: the one restarted after a kill, or the first.
  ChildProcess& live_perception() {
    return restarted_perception_ ? *restarted_perception_ : *perception_;
  }

  const Scenario& sc_;
  const MissionOptions& options_;
  const std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  const std::string map_dir_;
  const std::string logs_;
  const std::string bin_ = executable_dir();
  const std::string pty_ = "/tmp/homeward-mission-autopilot";
  const std::string can_ = "ucan:/tmp/homeward-mission-can.sock";
  const std::string control_config_;
  // The operator speaks only through the ground link: homeward-control serves it on loopback
  // and sends its status to the station's port; the station answers whoever sent.
  std::unique_ptr<ScriptedOperator> op_;
  std::unique_ptr<OperatorScript> script_;
  std::unique_ptr<ipc::Subscriber<BenchTruth>> truths_;
  std::unique_ptr<ipc::Subscriber<ipc::ControlStatus>> statuses_;
  std::unique_ptr<ipc::Subscriber<ipc::LocalizationSnapshot>> snapshots_;
  std::unique_ptr<ChildProcess> hil_;
  std::unique_ptr<ChildProcess> perception_;
  std::unique_ptr<ChildProcess> control_;
  const World world_;
  // The runner's copy of the faults: it injects the process-level ones (kill, stall, stress,
  // the map's disk) and times every fault's detection and action from control's status. The
  // bench injects the rest into the simulated devices.
  FaultInjector faults_;
  std::unique_ptr<ChildProcess> restarted_perception_;
  std::unique_ptr<ChildProcess> stress_;
  bool stalled_ = false, killed_ = false, control_killed_ = false, fsize_limited_ = false;
  bool roudi_killed_ = false;
  ipc::RoudiProcess* roudi_ = nullptr;
  bool return_seen_ = false;
  bool mission_seen_ = false;
  double last_e2e_ = -1.0;
  MissionOutcome outcome_;
  MissionRecord& rec_ = outcome_.record;
  BenchTruth truth_;
  bool have_truth_ = false;
  ipc::ControlStatus status_;
  bool have_status_ = false;
  ipc::LocalizationSnapshot snap_;
  bool have_snapshot_ = false;
  bool returning_ = false;
  int64_t last_transition_ns_ = 0;
  int64_t timed_transition_ns_ = 0;
  int64_t start_ = 0;
  bool gps_failed_ = false;
  int64_t next_progress_ = 10 * kNsPerSecond;
  MissionJudge judge_;
};

std::string RealtimeMission::resolve_control_config(const Scenario& sc,
                                                    const MissionOptions& options,
                                                    const std::string& bin) {
  if (sc.return_control != "visual") {
    throw std::runtime_error("--realtime flies visual returns only (return.control: visual)");
  }
  if (!(sc.return_lighting == sc.learn_lighting)) {
    // The bench process renders on its own clock and is not told when the return begins.
    throw std::runtime_error("scenario " + sc.name +
                             ": a change of lighting between the phases is flown in lockstep only");
  }
  if (!options.control_config.empty()) {
    return options.control_config;
  }
  const std::string path =
      (fs::path(bin) / "../../config/control.yaml").lexically_normal().string();
  if (!fs::exists(path)) {
    throw std::runtime_error("no control configuration: pass --control-config");
  }
  return path;
}

RealtimeMission::RealtimeMission(const Scenario& sc, const MissionOptions& options)
    : sc_(sc),
      options_(options),
      map_dir_(options.out_dir + "/map"),
      logs_(options.out_dir + "/logs/"),
      control_config_(resolve_control_config(sc, options, bin_)),
      world_(sc.world, sc.learn_lighting, sc.world_seed_value(), sc.route_with_home()),
      faults_(sc.faults),
      judge_(MissionJudge::Config{sc.hover_s, seconds_to_ns(sc.effective_timeout_s()),
                                  12 * kNsPerSecond}) {
  fs::create_directories(options.out_dir + "/logs");
  fs::remove_all(map_dir_);
  faults_.count_start_from_mission();  // the bench's copy counts the same way
  rec_.mode = "realtime";
  roudi_ = &start_roudi_and_runtime(logs_ + "roudi.log");
  op_ = std::make_unique<ScriptedOperator>(options.out_dir + "/ground.key");
  script_ = std::make_unique<OperatorScript>(mission_for_scenario(sc),
                                             options.out_dir + "/route.waypoints", sc.altitude_m);
  truths_ = std::make_unique<ipc::Subscriber<BenchTruth>>(
      topics::kBenchTruth, ipc::SubscriberOptions{.queue_capacity = 256});
  statuses_ = std::make_unique<ipc::Subscriber<ipc::ControlStatus>>(
      ipc::topics::kControlStatus, ipc::SubscriberOptions{.queue_capacity = 64});
  snapshots_ = std::make_unique<ipc::Subscriber<ipc::LocalizationSnapshot>>(
      ipc::topics::kLocalizationSnapshot, ipc::SubscriberOptions{.queue_capacity = 64});
  start_processes();
}

std::vector<std::string> RealtimeMission::bench_arguments() const {
  // The bench plays hardware: its renderer must not take the CPU from the software under test
  // (a real camera renders nothing on the companion), so it runs niced.
  std::vector<std::string> args = {"/usr/bin/nice",
                                   "-n",
                                   "10",
                                   bin_ + "/homeward-hil",
                                   "--scenario",
                                   options_.scenario_path,
                                   "--pty-link",
                                   pty_,
                                   "--can",
                                   can_,
                                   "--control-config",
                                   control_config_,
                                   "--mission-from-operator",
                                   "--no-file-faults",
                                   "--autopilot",
                                   sc_.autopilot.backend,
                                   "--autopilot-dir",
                                   firmware_work_dir(sc_.autopilot, options_.out_dir)};
  // The scenario's faults as the runner has them (the fault matrix adds its entry to the base
  // file's), so that the bench injects the same ones.
  for (const auto& f : sc_.faults) {
    args.push_back("--fault");
    args.push_back(f.type + "," + f.after + "," + number(f.at_s) + "," + number(f.duration_s) +
                   "," + number(f.magnitude));
  }
  return args;
}

void RealtimeMission::start_processes() {
  hil_ = std::make_unique<ChildProcess>(bench_arguments(), logs_ + "hil.log");
  for (int i = 0; i < 500 && !fs::exists(pty_); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!fs::exists(pty_)) {
    throw std::runtime_error("homeward-hil did not open its autopilot port (see " + logs_ +
                             "hil.log)");
  }
  perception_ = std::make_unique<ChildProcess>(
      std::vector<std::string>{bin_ + "/homeward-perception", "--map", map_dir_, "--flight-log",
                               logs_},
      logs_ + "perception.log");
  // A bench, not a vehicle: it flies where the user may not have SCHED_FIFO (the report carries
  // the loop's wake-up figures and whether real time was granted).
  // clang-format off
  control_ = std::make_unique<ChildProcess>(
      std::vector<std::string>{bin_ + "/homeward-control", "--allow-non-rt", "--flight-log", logs_,
                               "--config", control_config_, "--serial", pty_, "--can", can_,
                               "--return-speed",
                               sc_.return_speed_learned ? std::string("learn")
                                                        : number(sc_.return_speed_mps),
                               "--altitude-offset", number(sc_.return_altitude_offset_m),
                               "--profile", sc_.autopilot.profile, "--ground-key", op_->key_path(),
                               "--ground-bind", "127.0.0.1:0",
                               "--ground-peer", "127.0.0.1:" + std::to_string(op_->port())},
      logs_ + "control.log");
  // clang-format on
}

MissionOutcome RealtimeMission::run() {
  start_ = monotonic_now_ns();
  for (int64_t next = start_;; next += 20 * kNsPerMs) {
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
        std::chrono::nanoseconds(next)));  // steady_clock is CLOCK_MONOTONIC on Linux
    const int64_t now = monotonic_now_ns();
    const int64_t t = now - start_;
    watch_processes(t);
    take_statuses();
    returning_ = have_state(ipc::ControlState::kReturn);
    take_snapshots(t);
    take_truths(t);
    if (returning_ || have_state(ipc::ControlState::kHomeHover)) {
      rec_.snapshot_age_ms.push_back(status_.snapshot_age_ms);
      if (status_.capture_to_command_ms != last_e2e_) {
        last_e2e_ = status_.capture_to_command_ms;
        rec_.capture_to_command_ms.push_back(last_e2e_);
      }
    }
    gps_failed_ = have_truth_ && !truth_.gps_ok;
    if (have_truth_) {
      inject_process_faults(now - truth_.start_ns, t);
    }
    play_operator(now, t);
    judge_tick(t);
    print_progress(t);
    if (judge_.over(t)) {
      rec_.duration_s = ns_to_seconds(t);
      break;
    }
  }
  return conclude();
}

// A process that exits when no fault asked for it ends the mission as a failsafe.
void RealtimeMission::watch_processes(int64_t t) {
  for (ChildProcess* p : {hil_.get(), perception_.get(), control_.get()}) {
    const bool expected = (p == perception_.get() && (killed_ || restarted_perception_)) ||
                          (p == control_.get() && control_killed_);
    if (!expected && !p->running() && !judge_.decided()) {
      std::printf("[%7.2f s] mission: %s exited (%d); see %s%s.log\n", ns_to_seconds(t),
                  p->name().c_str(), p->exit_code(), logs_.c_str(), p->name().c_str());
      judge_.finish("failsafe", t, 0);
    }
  }
}

void RealtimeMission::take_statuses() {
  while (statuses_->take([&](const ipc::ControlStatus& s) { status_ = s; })) {
    have_status_ = true;
    if (status_.last_transition_t_ns != 0 && status_.last_transition_t_ns != last_transition_ns_) {
      last_transition_ns_ = status_.last_transition_t_ns;
      record_transition(rec_, ns_to_seconds(status_.last_transition_t_ns - start_),
                        status_.previous_state, status_.state,
                        static_cast<control::Cause>(status_.last_transition_cause));
    }
    rec_.control_rt_granted = status_.rt_granted != 0;
    if (status_.command_to_wire_max_us > 0) {
      rec_.command_to_wire_us =
          std::array<double, 3>{static_cast<double>(status_.command_to_wire_p50_us),
                                static_cast<double>(status_.command_to_wire_p99_us),
                                static_cast<double>(status_.command_to_wire_max_us)};
    }
    if (status_.wakeup_max_us > 0) {
      rec_.control_wakeup_us = std::array<double, 3>{static_cast<double>(status_.wakeup_p50_us),
                                                     static_cast<double>(status_.wakeup_p99_us),
                                                     static_cast<double>(status_.wakeup_max_us)};
    }
  }
}

void RealtimeMission::take_snapshots(int64_t t) {
  while (snapshots_->take([&](const ipc::LocalizationSnapshot& s) {
    snap_ = s;
    have_snapshot_ = true;
    ++rec_.vo_frames;
    rec_.vo_failures += s.vo_ok ? 0 : 1;
    rec_.perception_frame_ms.push_back(static_cast<double>(s.publish_t_ns - s.image_t_ns) / 1e6);
    if (s.phase == ipc::Phase::kLearn && !rec_.home && have_truth_) {
      rec_.home = vec3(truth_.p_enu);
    }
    if (s.localization_attempt != 0 && have_truth_) {
      rec_.keyframes.push_back(keyframe_sample(rec_, ns_to_seconds(t), vec3(truth_.p_enu),
                                               truth_.rpy[2], rotation(truth_.q_world_sensor),
                                               s.localization_attempt == 1,
                                               static_cast<int>(s.localization_inliers)));
    }
  })) {
  }
}

void RealtimeMission::take_truths(int64_t t) {
  while (truths_->take([&](const BenchTruth& b) {
    truth_ = b;
    have_truth_ = true;
    for (int i = 0; i < b.event_count; ++i) {
      rec_.autopilot_events.push_back(std::string(b.events[i]));
      faults_.on_autopilot_event(b.events[i], b.t_ns - b.start_ns);
      if (b.event_failsafe[i] && std::string(b.events[i]).find("EKF") == std::string::npos) {
        faults_.on_autopilot_failsafe(b.t_ns - b.start_ns);
        if (gps_failed_ && status_.state != ipc::ControlState::kManual) {
          judge_.finish("failsafe", t, 3 * kNsPerSecond);
        }
      }
    }
    on_truth(b);
  })) {
  }
}

// One sample of the bench's truth, with what control and perception said at the time.
void RealtimeMission::on_truth(const BenchTruth& b) {
  TickSample s;
  s.t_s = ns_to_seconds(b.t_ns - start_);
  s.p = vec3(b.p_enu);
  s.roll = b.rpy[0];
  s.pitch = b.rpy[1];
  s.yaw = b.rpy[2];
  s.C_world_sensor = rotation(b.q_world_sensor);
  if (have_snapshot_) {
    record_localization(s, snap_);
  }
  s.gimbal_roll = b.gimbal_joints[0];
  s.gimbal_pitch = b.gimbal_joints[1];
  s.gimbal_yaw = b.gimbal_joints[2];
  s.autopilot_mode = drivers::to_string(static_cast<drivers::FlightMode>(b.autopilot_mode));
  if (have_status_) {
    s.cmd_roll = status_.cmd_roll_rad;
    s.cmd_pitch = status_.cmd_pitch_rad;
    s.cmd_yaw_rate = status_.cmd_yaw_rate_rad_s;
    s.cmd_climb = status_.cmd_climb_rate_mps;
    s.cross_track_estimated_m = status_.cross_track_m;
    s.speed_limit = status_.speed_limit;
    s.snapshot_age_ms = status_.snapshot_age_ms;
    s.state = control::to_string(status_.state);
  } else {
    s.state = "IDLE";
  }
  s.returning = returning_;
  if (have_state(ipc::ControlState::kLearn)) {
    rec_.learned_path.push_back(s.p);
    rec_.learned_ticks.push_back(s);
  }
  rec_.ticks.push_back(std::move(s));
}

// Detection and action on control's own clock: the transition's exact time, and the status's
// cycle time for flags (ControlStatus comes at 10 Hz, so a flag is timed to within 100 ms late;
// a transition exactly); also on the runner's clock, which goes on when control's status stops
// (control_kill).
void RealtimeMission::time_faults(int64_t tb) {
  // On control's transition time, as the bench's copy does: anchored on when each copy saw the
  // status, the two disagreed by up to a status period (10 Hz), and a pilot's switch the bench
  // made 100 ms before the runner's start of the fault went unattributed.
  const int64_t entered =
      status_.last_transition_t_ns != 0 ? status_.last_transition_t_ns - truth_.start_ns : tb;
  if (status_.state == ipc::ControlState::kLearn) {
    faults_.on_learn_started(entered);
  }
  if (status_.state == ipc::ControlState::kReturn && !return_seen_) {
    return_seen_ = true;
    faults_.on_return_started(entered);
  }
  if (last_transition_ns_ != timed_transition_ns_) {
    timed_transition_ns_ = last_transition_ns_;
    faults_.on_tick(last_transition_ns_ - truth_.start_ns, status_.safety_flags, status_.state);
  }
  faults_.on_tick(std::max(status_.t_ns - truth_.start_ns, timed_transition_ns_ - truth_.start_ns),
                  status_.safety_flags, status_.state);
  faults_.on_tick(tb, status_.safety_flags, status_.state);
  faults_.on_vehicle(tb, vec3(truth_.p_enu), vec3(truth_.v_enu), truth_.mode_commands);
}

// Process-level faults, on the bench's clock (tb); t is the runner's, for the log lines.
void RealtimeMission::inject_process_faults(int64_t tb, int64_t t) {
  if (!mission_seen_ &&
      truth_.autopilot_mode == static_cast<uint8_t>(drivers::FlightMode::kMission)) {
    mission_seen_ = true;
    faults_.on_mission_started(tb);
  }
  if (have_status_) {
    time_faults(tb);
  }
  fault_perception(tb, t);
  kill_control(tb, t);
  kill_roudi(tb, t);
  fill_map_disk(tb);
  if (faults_.map_corruption_due(tb)) {
    corrupt_map_record(map_dir_);
  }
  start_cpu_stress(tb, t);
}

// control_kill: SIGKILL, once; the autopilot's own failsafe must take it from there.
void RealtimeMission::kill_control(int64_t tb, int64_t t) {
  if (faults_.control_down(tb) && !control_killed_) {
    control_->signal(SIGKILL);
    control_killed_ = true;
    std::printf("[%7.2f s] mission: control killed\n", ns_to_seconds(t));
  }
}

// roudi_kill: SIGKILL to iceoryx's daemon, once. The processes keep the shared memory they
// mapped; what goes on flowing, and what control does when it does not, is the measurement.
void RealtimeMission::kill_roudi(int64_t tb, int64_t t) {
  if (faults_.roudi_down(tb) && !roudi_killed_) {
    ::kill(roudi_->pid(), SIGKILL);
    roudi_killed_ = true;
    std::printf("[%7.2f s] mission: RouDi killed\n", ns_to_seconds(t));
  }
}

// disk_full: perception's file-size limit below every segment's size while it lasts, so that
// its map writes fail with EFBIG.
void RealtimeMission::fill_map_disk(int64_t tb) {
  if (faults_.disk_full(tb) == fsize_limited_) {
    return;
  }
  fsize_limited_ = !fsize_limited_;
  const rlimit limit{fsize_limited_ ? 4096u : RLIM_INFINITY, RLIM_INFINITY};
  prlimit(live_perception().pid(), RLIMIT_FSIZE, &limit, nullptr);
}

// perception_kill (SIGKILL, then a fresh process on the map) or perception_stall (SIGSTOP
// until the fault ends, then SIGCONT).
void RealtimeMission::fault_perception(int64_t tb, int64_t t) {
  ChildProcess& live = live_perception();
  if (faults_.perception_down(tb)) {
    if (!killed_ && !stalled_) {
      bool is_kill = false;
      for (const auto& f : sc_.faults) {
        is_kill = is_kill || f.type == "perception_kill" || f.type == "perception_kill_learn";
      }
      live.signal(is_kill ? SIGKILL : SIGSTOP);
      (is_kill ? killed_ : stalled_) = true;
      std::printf("[%7.2f s] mission: perception %s\n", ns_to_seconds(t),
                  is_kill ? "killed" : "stopped");
    }
  } else if (stalled_) {
    live.signal(SIGCONT);
    stalled_ = false;
  }
  if (killed_ && faults_.perception_restart_due(tb)) {
    restarted_perception_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{bin_ + "/homeward-perception", "--map", map_dir_},
        logs_ + "perception-restarted.log");
    killed_ = false;
    std::printf("[%7.2f s] mission: perception restarted\n", ns_to_seconds(t));
  }
}

void RealtimeMission::start_cpu_stress(int64_t tb, int64_t t) {
  for (const auto& f : sc_.faults) {
    if (f.type == "cpu_stress" && !stress_ && tb >= seconds_to_ns(f.at_s) && f.after == "start") {
      stress_ = std::make_unique<ChildProcess>(
          std::vector<std::string>{"/usr/bin/stress-ng", "--cpu", "0", "--timeout",
                                   number(std::max(1.0, f.duration_s)) + "s"},
          logs_ + "stress-ng.log");
      std::printf("[%7.2f s] mission: stress-ng on every core\n", ns_to_seconds(t));
    }
  }
}

// The scripted operator, at the ground station: the route goes up once the companion is heard,
// MISSION_START once the autopilot has accepted it. The radio link's loss
// (operator_link_loss) is the runner's to play: the station's datagrams neither go nor come
// while it lasts.
void RealtimeMission::play_operator(int64_t now, int64_t t) {
  if (have_truth_) {
    if (const ipc::CommandType c = faults_.operator_command_due(now - truth_.start_ns);
        c != ipc::CommandType::kNone) {
      op_->say(c);
    }
  }
  op_->tick(t, have_truth_ && faults_.operator_link_down(now - truth_.start_ns));
  if (!op_->firmware_problem().empty() && !judge_.decided()) {
    // The companion named a firmware parameter that makes the return unsafe: nothing is flown.
    judge_.finish("refused", t, 30 * kNsPerSecond);  // as lockstep: the start-mission is refused
  }
  OperatorScript::Vehicle vehicle;
  vehicle.ready_for_route = op_->station().vehicle().heard && t >= 2 * kNsPerSecond;
  // The pilot has armed it on the pad (ArduPilot SITL: once its pre-arm checks passed, which
  // takes the EKF's settling; MISSION_START before that would start AUTO disarmed).
  vehicle.ready_to_start = have_truth_ && truth_.armed;
  vehicle.flying_mission =
      have_truth_ && truth_.autopilot_mode == static_cast<uint8_t>(drivers::FlightMode::kMission);
  vehicle.altitude_m = truth_.p_enu[2];
  script_->tick(t, vehicle, *op_);
}

void RealtimeMission::judge_tick(int64_t t) {
  MissionJudge::Tick tick;
  tick.t_ns = t;
  tick.at_home = have_state(ipc::ControlState::kHomeHover);
  tick.manual_after_gps_loss = have_state(ipc::ControlState::kManual) && gps_failed_;
  tick.mission_started = script_->mission_started();
  tick.collided = truth_.collided;
  tick.landing = truth_.autopilot_mode == static_cast<uint8_t>(drivers::FlightMode::kLand);
  tick.landed = truth_.landed;
  tick.touchdown_speed_mps = truth_.touchdown_speed_mps;
  tick.p_enu = vec3(truth_.p_enu);
  judge_.on_tick(tick);
}

void RealtimeMission::print_progress(int64_t t) {
  if (!options_.progress || t < next_progress_) {
    return;
  }
  next_progress_ += 10 * kNsPerSecond;
  std::printf(
      "[%7.2f s] %-10s at (%6.1f, %6.1f, %5.1f) m, %4.0f m to home on the route, "
      "wake-up p99 %u us\n",
      ns_to_seconds(t), have_status_ ? control::to_string(status_.state) : "-", truth_.p_enu[0],
      truth_.p_enu[1], truth_.p_enu[2], status_.distance_to_home_m, status_.wakeup_p99_us);
  std::fflush(stdout);
}

MissionOutcome RealtimeMission::conclude() {
  control_->stop();
  perception_->stop();
  hil_->stop();
  // The ground link as the station saw it: what came down the radio, what was acknowledged,
  // and vehicle frames that failed signing (the companion's own counts stay in its process).
  rec_.ground_bytes_out = op_->station().vehicle().bytes_in;
  rec_.ground_commands = op_->commands_accepted();
  rec_.ground_rejected = op_->station().vehicle().rejected;
  rec_.firmware_parameters = op_->firmware_parameters();
  rec_.firmware_problem = op_->firmware_problem();
  conclude_mission(judge_, map_dir_, sc_.return_altitude_offset_m, faults_, rec_);
  rec_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  outcome_.report_json =
      write_report(sc_, rec_, world_.containers(), options_.out_dir, outcome_.pass);
  return outcome_;
}

}  // namespace

MissionOutcome run_realtime_mission(const Scenario& sc, const MissionOptions& options) {
  return RealtimeMission(sc, options).run();
}

}  // namespace homeward::hil
