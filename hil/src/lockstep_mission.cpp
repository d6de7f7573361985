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
#include "homeward/control_rt/control_log.hpp"
#include "homeward/control_rt/control_loop_body.hpp"
#include "homeward/control_rt/ground_command_relay.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/control_rt/vehicle_state_builder.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/flightlog/flight_recorder.hpp"
#include "homeward/hil/ardupilot_sitl.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/gps_failure_cue.hpp"
#include "homeward/hil/lockstep_ports.hpp"
#include "homeward/hil/mission_judge.hpp"
#include "homeward/hil/mission_recording.hpp"
#include "homeward/hil/operator_script.hpp"
#include "homeward/hil/scripted_operator.hpp"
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

namespace {

// One lockstep mission: the bench, perception's core and homeward-control's loop body
// (ControlLoopBody, with the drivers' protocol halves behind its ports), all on one simulated
// clock. Each physics step moves the world and the bytes between the devices and the
// companion; a camera frame goes through perception when one is due; a control tick runs the
// operator's script, the ground link, one loop cycle and the records when one is due. The
// order of the steps is the mission's: it is deterministic.
class LockstepMission {
 public:
  LockstepMission(const Scenario& sc, const MissionOptions& options);
  MissionOutcome run();

 private:
  static control::ControlConfig control_config(const Scenario& sc, const MissionOptions& options);
  static perception::PerceptionConfig perception_config(const Scenario& sc,
                                                        const std::string& map_dir);
  static std::string fresh_map_dir(const std::string& out_dir);

  void step_world(int64_t t);
  void inject_host_faults(int64_t t);
  void exchange_device_bytes(int64_t t, bool control_alive);
  void take_camera_frame(int64_t t);
  void record_frame(int64_t t, const perception::FrameReport& fr);
  void watch_dead_control(int64_t t);
  void control_tick(int64_t t);
  void play_operator(int64_t t, const drivers::AutopilotTelemetry& telemetry);
  void play_gps_cues(int64_t t);
  void start_gps_return(int64_t t);
  void fail_gps(int64_t t);
  void relay_ground(int64_t t);
  void step_control(int64_t t);
  void on_transitions(int64_t t);
  uint32_t parameters_told_ = 0;  // the generation of the firmware parameters printed
  void send_ground_status(int64_t t);
  void watch_autopilot_events(int64_t t);
  void record_tick(int64_t t);
  void judge_tick(int64_t t);
  void print_progress(int64_t t);
  void set_file_size_limit(bool limited);
  MissionOutcome conclude();

  const Scenario& sc_;
  const MissionOptions& options_;
  const std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  const std::string map_dir_;
  control::ControlConfig cc_;
  perception::PerceptionConfig pc_;
  Bench bench_;
  drivers::AutopilotLink link_;
  drivers::mavlink::Parser parser_;
  drivers::GimbalLink glink_;
  LockstepPorts ports_;
  control::ControlLoopBody body_;
  control::LoopReport report_;
  std::vector<control::Transition> transitions_;  // this tick's, from the body's ring
  std::unique_ptr<perception::PerceptionCore> perception_;
  // The flight logs the two processes write, here on the simulated clock.
  flightlog::FlightRecorder control_recorder_;
  control::ControlLog control_log_;
  flightlog::FlightRecorder perception_recorder_;
  perception::PerceptionLog perception_log_;
  FaultInjector faults_;
  bool fsize_limited_ = false;

  std::unique_ptr<ipc::StereoFrame> frame_ = std::make_unique<ipc::StereoFrame>();
  ipc::VehicleState vehicle_state_;
  std::vector<uint8_t> bytes_;
  std::vector<can_frame> can_in_;
  std::array<uint8_t, drivers::AutopilotLink::kOutputCapacity> link_out_{};
  std::array<can_frame, drivers::GimbalLink::kMaxFramesOut> gimbal_out_{};
  std::vector<uint8_t> to_autopilot_;
  // The ground link: a fresh key per run in a 0600 file (read back through the same check
  // homeward-control applies), the companion's GroundLink and the operator's GroundStation on
  // two UDP sockets on loopback.
  ScriptedOperator op_;
  OperatorScript script_;
  control::GroundLink ground_;
  drivers::UdpSocket vehicle_socket_;
  std::vector<uint8_t> ground_out_;
  int64_t ground_heard_ns_ = 0;
  std::vector<uint8_t> udp_in_ = std::vector<uint8_t>(4096);
  std::unique_ptr<drivers::mission::Mission> relayed_mission_ =
      std::make_unique<drivers::mission::Mission>();
  bool return_sent_ = false;

  MissionOutcome outcome_;
  MissionRecord& rec_ = outcome_.record;
  const int64_t frame_period_;
  const int64_t control_period_;
  const int64_t latency_;
  const int64_t timeout_;
  int64_t next_frame_;
  int64_t next_control_;
  uint64_t sequence_ = 0;
  bool gps_failed_ = false;
  int64_t return_started_ns_ = -1;  // the first entry into RETURN
  bool mission_flying_ = false;     // the autopilot reported the mission mode
  // return.control: gps, the paper's first experiment: the autopilot flies the route back under
  // GPS with the taught headings, while perception localizes against the map all the way.
  const bool gps_return_;
  bool returning_gps_ = false;
  bool at_return_altitude_ = false;
  int64_t mission_done_ns_ = -1;
  GpsFailureCue gps_failure_cue_;
  std::size_t events_seen_ = 0;
  int64_t next_progress_ = 10 * kNsPerSecond;
  MissionJudge judge_;
};

control::ControlConfig LockstepMission::control_config(const Scenario& sc,
                                                       const MissionOptions& options) {
  control::ControlConfig cc = options.control_config.empty()
                                  ? control::ControlConfig{}
                                  : control::load_control_config(options.control_config);
  cc.follower.speed_mps = sc.return_speed_mps;
  cc.follower.speed_source = sc.return_speed_learned ? "learn" : "fixed";
  cc.follower.altitude_offset_m = sc.return_altitude_offset_m;
  cc.autopilot.profile = sc.autopilot.profile == "px4" ? drivers::AutopilotProfile::kPx4
                                                       : drivers::AutopilotProfile::kArduPilot;
  // The position-loss failsafe control excuses is the one the bench's firmware is set to (the
  // parameters homeward-control is configured with, as an operator sets them from the
  // autopilot's): SITL's from the file it is given, the simulated autopilot's from the scenario.
  const FirmwareParams& fw = sc.autopilot.params;
  cc.authority.fs_ekf_action =
      sc.autopilot.backend == "sitl"
          ? static_cast<int>(sitl_parameter(fw, "FS_EKF_ACTION", fw.fs_ekf_action, 1))
          : fw.fs_ekf_action;
  cc.authority.com_posctl_navl = fw.posctl_navl;
  return cc;
}

// The output folder, with no map from an earlier run in it.
std::string LockstepMission::fresh_map_dir(const std::string& out_dir) {
  fs::create_directories(out_dir);
  const std::string map_dir = out_dir + "/map";
  fs::remove_all(map_dir);
  return map_dir;
}

perception::PerceptionConfig LockstepMission::perception_config(const Scenario& sc,
                                                                const std::string& map_dir) {
  perception::PerceptionConfig pc;
  pc.map_dir = map_dir;
  // Simulated time, deterministic either way: inline, localization, loading and refinement run
  // on the frame's thread; threaded, on their own threads as in homeward-perception, with each
  // localization applied a fixed number of frames after its keyframe and the loader and the
  // refinement waited on (the real-time mode runs the process, free-running).
  pc.localization_thread = sc.perception == "threaded";
  pc.result_latency_frames = pc.localization_thread ? sc.perception_result_latency_frames : -1;
  return pc;
}

// The operator uploads the route over the ground link: the autopilot starts empty (Bench's
// false).
LockstepMission::LockstepMission(const Scenario& sc, const MissionOptions& options)
    : sc_(sc),
      options_(options),
      map_dir_(fresh_map_dir(options.out_dir)),
      cc_(control_config(sc, options)),
      pc_(perception_config(sc, map_dir_)),
      bench_(sc, cc_.mount, false, firmware_work_dir(sc.autopilot, options.out_dir)),
      link_(cc_.autopilot),
      glink_(cc_.gimbal),
      ports_(link_, glink_),
      body_(cc_, ports_.ports()),
      perception_(std::make_unique<perception::PerceptionCore>(pc_)),
      control_recorder_(options.out_dir + "/control.ulg", "homeward-control",
                        control::ControlLog::topics(), 0),
      control_log_(control_recorder_),
      perception_recorder_(options.out_dir + "/perception.ulg", "homeward-perception",
                           perception::PerceptionLog::topics(), 0),
      perception_log_(perception_recorder_),
      faults_(sc.faults),
      op_(options.out_dir + "/ground.key"),
      script_(bench_.route_mission(), options.out_dir + "/route.waypoints", sc.altitude_m),
      ground_(cc_.ground, drivers::mavlink::read_signing_key_file(op_.key_path())),
      vehicle_socket_("127.0.0.1:0"),
      frame_period_(static_cast<int64_t>(1e9 / sc.camera.rate_hz)),
      control_period_(static_cast<int64_t>(1e9 / cc_.rt.rate_hz)),
      latency_(static_cast<int64_t>(sc.perception_latency_ms * 1e6)),
      timeout_(seconds_to_ns(sc.effective_timeout_s())),
      next_frame_(frame_period_),
      next_control_(control_period_),
      gps_return_(sc.return_control == "gps"),
      gps_failure_cue_(sc),
      judge_(MissionJudge::Config{sc.hover_s, timeout_, 10 * kNsPerSecond}) {
  bench_.set_parallel_rendering(true);
  body_.set_log(&control_log_);
  rec_.mode = pc_.localization_thread ? "lockstep, threaded perception" : "lockstep";
  control_recorder_.start();
  perception_recorder_.start();
  faults_.count_start_from_mission();
  std::signal(SIGXFSZ, SIG_IGN);  // disk_full: writes past the limit fail with EFBIG instead
  vehicle_socket_.set_peer("127.0.0.1:" + std::to_string(op_.port()));
  op_.set_vehicle("127.0.0.1:" + std::to_string(vehicle_socket_.local_port()));
}

MissionOutcome LockstepMission::run() {
  for (int64_t t = kPhysicsStepNs;; t += kPhysicsStepNs) {
    step_world(t);
    const bool control_alive = !faults_.control_down(t);
    exchange_device_bytes(t, control_alive);
    if (t >= next_frame_) {
      next_frame_ += frame_period_;
      take_camera_frame(t);
    }
    if (t < next_control_) {
      continue;
    }
    next_control_ += control_period_;
    if (control_alive) {
      control_tick(t);
    } else {
      watch_dead_control(t);
    }
    if (judge_.over(t)) {
      rec_.duration_s = ns_to_seconds(t);
      break;
    }
  }
  return conclude();
}

void LockstepMission::step_world(int64_t t) {
  faults_.apply(t, bench_);
  bench_.step(t, ns_to_seconds(kPhysicsStepNs));
  inject_host_faults(t);
  if (!gps_failed_ && faults_.gps_lost_early(t)) {
    fail_gps(t);
  }
}

// The faults the companion's host suffers: a full disk, a damaged map record.
void LockstepMission::inject_host_faults(int64_t t) {
  // disk_full: the file-size limit below every segment's size makes map writes fail.
  if (faults_.disk_full(t) != fsize_limited_) {
    set_file_size_limit(!fsize_limited_);
  }
  if (faults_.map_corruption_due(t)) {
    const std::string damaged = corrupt_map_record(map_dir_);
    if (!damaged.empty()) {
      std::printf("bench: map_corrupt: %s\n", damaged.c_str());
    }
  }
}

void LockstepMission::set_file_size_limit(bool limited) {
  fsize_limited_ = limited;
  rlimit limit{};
  getrlimit(RLIMIT_FSIZE, &limit);
  limit.rlim_cur = limited ? 4096 : limit.rlim_max;
  setrlimit(RLIMIT_FSIZE, &limit);
}

// The serial link and the CAN bus, both ways, through the faults that disturb them (nothing
// goes from a dead control process, nothing reaches it).
void LockstepMission::exchange_device_bytes(int64_t t, bool control_alive) {
  const VehicleTruth& truth = bench_.vehicle().truth();
  bytes_.clear();
  bench_.autopilot().transmit(t, truth, bytes_);
  faults_.disturb_serial(t, bytes_);
  if (!faults_.serial_cut(t) && control_alive) {
    for (std::size_t off = 0; off < bytes_.size();) {
      off += parser_.push(bytes_.data() + off, bytes_.size() - off);
      drivers::mavlink::Frame f;
      while (parser_.next(f)) {
        link_.on_frame(f, t);
      }
    }
  }
  can_in_.clear();
  bench_.gimbal_node().transmit(t, can_in_);
  can_frame noise[1];
  const bool bus_up = !faults_.can_silent(t);
  const int noise_count = faults_.can_garbage(t, noise, 1);
  if (control_alive) {
    for (const auto& f : can_in_) {
      if (bus_up) {
        glink_.on_frame(f, t);
      }
    }
    for (int i = 0; i < noise_count; ++i) {
      glink_.on_frame(noise[i], t);
    }
  }
  for (int i = 0; i < noise_count; ++i) {
    bench_.gimbal_node().receive(noise[i], t);
  }
  if (!control_alive) {
    return;
  }
  const std::size_t n = link_.produce(t, link_out_.data());
  to_autopilot_.assign(link_out_.begin(), link_out_.begin() + static_cast<long>(n));
  faults_.disturb_serial(t, to_autopilot_);
  if (!faults_.serial_cut(t)) {
    bench_.autopilot().receive(to_autopilot_.data(), to_autopilot_.size(), t);
  }
  const std::size_t m = glink_.produce(t, gimbal_out_.data());
  for (std::size_t i = 0; bus_up && i < m; ++i) {
    bench_.gimbal_node().receive(gimbal_out_[i], t);
  }
}

// SITL's firmware spends 40-50 s on the pad settling its EKF before the mission: the camera is
// switched on when the mission starts (the simulated autopilot starts it at once, and its runs
// keep their frames from the first).
void LockstepMission::take_camera_frame(int64_t t) {
  if (sc_.autopilot.backend != "sim" && !mission_flying_) {
    return;
  }
  if (faults_.perception_restart_due(t)) {
    // A new process: VO from scratch, the map from disk.
    perception_ = std::make_unique<perception::PerceptionCore>(pc_);
    std::printf("[%7.2f s] bench: perception restarted\n", ns_to_seconds(t));
  }
  if (faults_.camera_drop(t)) {
    return;
  }
  if (faults_.camera_freeze(t) && sequence_ > 0) {
    frame_->t_ns = t;  // the same pixels, a new time stamp and sequence number
    frame_->sequence = sequence_++;
  } else {
    bench_.render(t, sequence_++, *frame_);
  }
  if (faults_.camera_black(t)) {
    blacken(*frame_);
  }
  if (faults_.perception_down(t)) {
    return;
  }
  perception_->on_vehicle_state(vehicle_state_);
  ipc::LocalizationSnapshot s;
  const perception::FrameReport fr = perception_->process(*frame_, s);
  s.publish_t_ns = t + latency_;
  perception_log_.on_frame(fr, s, s.publish_t_ns);
  faults_.corrupt(t, s);
  if (!fr.duplicate) {
    ports_.publish_snapshot(s);
  }
  record_frame(t, fr);
}

void LockstepMission::record_frame(int64_t t, const perception::FrameReport& fr) {
  const VehicleTruth& truth = bench_.vehicle().truth();
  ++rec_.vo_frames;
  rec_.vo_failures += fr.vo.ok ? 0 : 1;
  rec_.perception_frame_ms.push_back(fr.frame_ms);
  if (return_started_ns_ >= 0 && t - return_started_ns_ <= 10 * kNsPerSecond) {
    rec_.handover_frame_ms.push_back(fr.frame_ms);
  }
  if (!fr.duplicate) {
    rec_.stage_extraction_ms.push_back(fr.vo.timing.extraction_ms());
    rec_.stage_stereo_ms.push_back(fr.vo.timing.stereo_ms);
    rec_.stage_matching_ms.push_back(fr.vo.timing.matching_ms);
    rec_.stage_estimation_ms.push_back(fr.vo.timing.estimation_ms());
    if (fr.keyframe_localization) {
      rec_.stage_localization_ms.push_back(fr.localization_ms);
    }
  }
  if (perception_->phase() == ipc::Phase::kLearn && !rec_.home && fr.vo.new_keyframe) {
    rec_.home = truth.p_enu;
  }
  if (fr.keyframe_localization) {
    rec_.keyframes.push_back(keyframe_sample(rec_, ns_to_seconds(t), truth.p_enu, truth.yaw,
                                             bench_.T_world_sensor().C(), fr.localized,
                                             fr.localization_inliers));
  }
}

// Nothing runs in a dead control process; the bench still watches how the flight ends.
void LockstepMission::watch_dead_control(int64_t t) {
  const VehicleTruth& truth = bench_.vehicle().truth();
  faults_.on_tick(t, report_.status.safety_flags, body_.state());
  faults_.on_vehicle(t, truth.p_enu, truth.v_enu, bench_.autopilot().mode_commands());
  const auto& events = bench_.autopilot().events();
  for (; events_seen_ < events.size(); ++events_seen_) {
    const auto& e = events[events_seen_];
    std::printf("[%7.2f s] autopilot: %s\n", ns_to_seconds(e.t_ns), e.text.c_str());
    rec_.autopilot_events.push_back(e.text);
    if (e.failsafe) {
      faults_.on_autopilot_failsafe(t);
      judge_.finish("failsafe", t, 5 * kNsPerSecond);
    }
  }
  if (truth.landed) {
    judge_.finish(truth.touchdown_speed_mps > 1.5 ? "crash" : "failsafe", t, 0);
  }
  if (t >= timeout_) {
    judge_.finish("timeout", t, 0);
  }
}

void LockstepMission::control_tick(int64_t t) {
  play_operator(t, link_.telemetry(t));
  play_gps_cues(t);
  relay_ground(t);
  step_control(t);
  on_transitions(t);
  send_ground_status(t);
  watch_autopilot_events(t);
  record_tick(t);
  judge_tick(t);
  print_progress(t);
}

// The scripted operator, at the ground station: every command goes over the signed MAVLink
// ground link, through real UDP sockets on loopback. The firmware stores a mission only once it
// has booted: the operator waits for the vehicle armed on the pad, as a pilot's checklist has it.
void LockstepMission::play_operator(int64_t t, const drivers::AutopilotTelemetry& telemetry) {
  OperatorScript::Vehicle vehicle;
  vehicle.ready_for_route = t >= kNsPerSecond / 2 && telemetry.armed;
  vehicle.ready_to_start = telemetry.armed;
  vehicle.flying_mission = telemetry.mode == drivers::FlightMode::kMission;
  // The operator sees the vehicle's height (as the real-time bench's operator does), not the
  // autopilot's local-frame estimate: cued on PX4 SITL's LOCAL_POSITION_NED, one learn never
  // began though the vehicle was 11.7 m up against the cue's 11.5 m.
  vehicle.altitude_m = bench_.vehicle().truth().p_enu[2];
  script_.tick(t, vehicle, op_);
  if (script_.mission_started() && !mission_flying_ && vehicle.flying_mission) {
    faults_.on_mission_started(t);
    mission_flying_ = true;
  }
  if (sc_.return_command_at_route_end && !return_sent_ && bench_.autopilot().mission_complete()) {
    mission_done_ns_ = mission_done_ns_ < 0 ? t : mission_done_ns_;
    if (t - mission_done_ns_ >= kNsPerSecond) {
      op_.say(ipc::CommandType::kReturn);
      return_sent_ = true;
    }
  }
}

// The scenario's cue for the return: a GPS-flown one a second after the route's end, or the
// loss of GPS (a second after the route's end, or at a time).
void LockstepMission::play_gps_cues(int64_t t) {
  const bool route_done = bench_.autopilot().mission_complete();
  if (gps_return_) {
    if (!returning_gps_ && route_done) {
      mission_done_ns_ = mission_done_ns_ < 0 ? t : mission_done_ns_;
      if (t - mission_done_ns_ >= kNsPerSecond) {
        start_gps_return(t);
      }
    }
  } else if (!gps_failed_ && gps_failure_cue_.due(t, route_done)) {
    fail_gps(t);
  }
}

void LockstepMission::fail_gps(int64_t t) {
  bench_.autopilot().set_gps_available(false, t);
  faults_.on_gps_lost(t);
  gps_failed_ = true;
}

// The route flown back as a new GPS mission, each leg with its taught heading.
void LockstepMission::start_gps_return(int64_t t) {
  std::vector<Eigen::Vector3d> back;
  std::vector<double> yaw;
  const double z = sc_.altitude_m + sc_.return_altitude_offset_m;
  for (auto it = sc_.waypoints.rbegin(); it != sc_.waypoints.rend(); ++it) {
    back.emplace_back(it->x(), it->y(), z);
  }
  for (std::size_t i = 0; i + 1 < back.size(); ++i) {
    const Eigen::Vector3d d = back[i] - back[i + 1];  // the taught direction of the leg
    yaw.push_back(std::atan2(d.y(), d.x()));
  }
  auto* sim = dynamic_cast<SimAutopilot*>(&bench_.autopilot());
  if (sim == nullptr) {
    throw std::runtime_error(
        "return.control: gps flies the route back as a new GPS mission, which the bench "
        "uploads only to its simulated autopilot (backend: sim)");
  }
  sim->restart_mission(back, sc_.return_speed_mps, yaw, t);
  faults_.on_return_started(t);
  relight_for_return(bench_, sc_, t);
  returning_gps_ = true;
  std::printf("[%7.2f s] bench: GPS return started (return.control: gps)\n", ns_to_seconds(t));
}

// The ground station's tick (what the vehicle sent, its heartbeat and upload replies), then the
// companion's end as homeward-control's helper thread does it: the commands that arrived go to
// the loop (relay_ground_commands), the mission on to the autopilot and its answer back.
void LockstepMission::relay_ground(int64_t t) {
  if (const ipc::CommandType c = faults_.operator_command_due(t); c != ipc::CommandType::kNone) {
    op_.say(c);
  }
  op_.tick(t, faults_.operator_link_down(t));
  for (std::size_t nb; (nb = vehicle_socket_.receive(udp_in_.data(), udp_in_.size())) > 0;) {
    if (!faults_.operator_link_down(t)) {
      ground_.on_bytes(udp_in_.data(), nb, t);
    }
  }
  relay_ground_commands(ground_, t, ground_heard_ns_,
                        [&](const ipc::OperatorCommand& c) { ports_.push_command(c); });
  if (ground_.take_mission(*relayed_mission_)) {
    link_.upload_mission(*relayed_mission_, t);
  }
  if (const auto mission_result = link_.take_mission_result()) {
    ground_.on_mission_result(*mission_result, relayed_mission_->count);
  }
}

// One cycle of homeward-control's loop body; what the helper thread then publishes
// (VehicleState from the loop's report) goes to perception.
void LockstepMission::step_control(int64_t t) {
  ports_.set_time(t);
  body_.cycle(t, t);
  body_.take_report(report_);
  transitions_.clear();
  for (control::Transition tr; body_.take_transition(tr);) {
    transitions_.push_back(tr);
  }
  vehicle_state_ =
      control::make_vehicle_state(report_.status, report_.autopilot, report_.gimbal, cc_.mount, t);
  if (returning_gps_) {
    // return.control: gps is the paper's experiment, not a mode of homeward's: the autopilot
    // flies home on a GPS mission while control stays in LEARN, and the experimenter has
    // perception localize all the way, as control would in RETURN.
    vehicle_state_.perception_mode = ipc::PerceptionMode::kLocalize;
  }
}

void LockstepMission::on_transitions(int64_t t) {
  for (const auto& tr : transitions_) {
    record_transition(rec_, ns_to_seconds(tr.t_ns), tr.from, tr.to, tr.cause);
    if (tr.to == control::State::kLearn) {
      faults_.on_learn_started(t);  // the first LEARN only: an anchor is set once
    }
    if (tr.to == control::State::kReturn && return_started_ns_ < 0) {
      return_started_ns_ = t;
    }
    if (tr.to == control::State::kReturn && tr.from == control::State::kLearn) {
      faults_.on_return_started(t);
      relight_for_return(bench_, sc_, t);
    }
  }
}

void LockstepMission::send_ground_status(int64_t t) {
  const auto& parameters = report_.autopilot.parameters;
  if (report_.firmware.verdict != control::FirmwareVerdict::kPending && parameters.count > 0 &&
      parameters.generation != parameters_told_) {
    parameters_told_ = parameters.generation;
    char values[256];
    control::describe_parameters(parameters, values, sizeof(values));
    rec_.firmware_parameters = values;
    rec_.firmware_problem = report_.firmware.problem;
    std::printf("[%7.2f s] control: firmware parameters read: %s\n", ns_to_seconds(t), values);
    if (rec_.firmware_problem.size() > 0) {
      std::printf("[%7.2f s] control: start-mission and learn refused: %s\n", ns_to_seconds(t),
                  report_.firmware.problem);
      // Nothing can be flown on this firmware: the run ends once the operator's start-mission
      // (sent when the vehicle is ready: SITL's pre-arm checks take 20-25 s) has been refused.
      judge_.finish("refused", t, 30 * kNsPerSecond);
    }
  }
  for (const auto& tr : transitions_) {
    ground_.on_transition(tr, t);
  }
  ground_.set_status(control::GroundStatus{report_.status, report_.phase, report_.localized,
                                           report_.inliers, report_.autopilot.parameters,
                                           report_.firmware});
  ground_out_.clear();
  ground_.produce(t, ground_out_);
  if (!faults_.operator_link_down(t)) {
    vehicle_socket_.send(ground_out_.data(), ground_out_.size());
  }
  if (faults_.ground_reflect(t)) {
    ground_.on_bytes(ground_out_.data(), ground_out_.size(), t);  // a looped radio
  }
}

void LockstepMission::watch_autopilot_events(int64_t t) {
  const auto& events = bench_.autopilot().events();
  for (; events_seen_ < events.size(); ++events_seen_) {
    const auto& e = events[events_seen_];
    rec_.autopilot_events.push_back(std::to_string(ns_to_seconds(e.t_ns)).substr(0, 7) +
                                    " s: " + e.text);
    std::printf("[%7.2f s] autopilot: %s\n", ns_to_seconds(e.t_ns), e.text.c_str());
    if (e.failsafe && e.text.find("EKF") == std::string::npos) {
      faults_.on_autopilot_failsafe(t);
      if (gps_failed_ && body_.state() != control::State::kManual) {
        judge_.finish("failsafe", t, 3 * kNsPerSecond);
      }
    }
  }
}

void LockstepMission::record_tick(int64_t t) {
  const VehicleTruth& truth = bench_.vehicle().truth();
  TickSample s;
  s.t_s = ns_to_seconds(t);
  s.p = truth.p_enu;
  s.roll = truth.roll;
  s.pitch = truth.pitch;
  s.yaw = truth.yaw;
  s.C_world_sensor = bench_.T_world_sensor().C();
  if (ports_.have_snapshot()) {
    record_localization(s, ports_.snapshot());
  }
  s.cmd_roll = report_.status.cmd_roll_rad;
  s.cmd_pitch = report_.status.cmd_pitch_rad;
  s.cmd_yaw_rate = report_.status.cmd_yaw_rate_rad_s;
  s.cmd_climb = report_.status.cmd_climb_rate_mps;
  s.gimbal_roll = bench_.gimbal().joints().roll;
  s.gimbal_pitch = bench_.gimbal().joints().pitch;
  s.gimbal_yaw = bench_.gimbal().joints().yaw;
  s.cross_track_estimated_m = report_.status.cross_track_m;
  s.speed_limit = report_.status.speed_limit;
  s.state = control::to_string(body_.state());
  s.autopilot_mode = drivers::to_string(bench_.autopilot().mode());
  s.snapshot_age_ms = report_.status.snapshot_age_ms;
  const control::State state = body_.state();
  faults_.on_tick(t, report_.status.safety_flags, state);
  faults_.on_vehicle(t, truth.p_enu, truth.v_enu, bench_.autopilot().mode_commands());
  // The climb (or descent) to the return's altitude offset is not path following: the
  // cross-track error counts from when the vehicle first reaches that altitude.
  const bool homeward = state == control::State::kReturn || returning_gps_;
  if (!at_return_altitude_ && homeward &&
      std::abs(truth.p_enu.z() - (sc_.altitude_m + sc_.return_altitude_offset_m)) < 0.5) {
    at_return_altitude_ = true;
  }
  s.returning = homeward && at_return_altitude_;
  if (state == control::State::kLearn && !returning_gps_) {
    rec_.learned_path.push_back(truth.p_enu);
    rec_.learned_ticks.push_back(s);
  }
  if (state == control::State::kReturn || state == control::State::kHomeHover) {
    rec_.snapshot_age_ms.push_back(report_.status.snapshot_age_ms);
    if (ports_.snapshot_new()) {
      rec_.capture_to_command_ms.push_back(report_.status.capture_to_command_ms);
    }
  }
  rec_.ticks.push_back(std::move(s));
}

void LockstepMission::judge_tick(int64_t t) {
  const VehicleTruth& truth = bench_.vehicle().truth();
  const control::State state = body_.state();
  MissionJudge::Tick tick;
  tick.t_ns = t;
  tick.at_home = state == control::State::kHomeHover ||
                 (returning_gps_ && bench_.autopilot().mission_complete());
  tick.manual_after_gps_loss = state == control::State::kManual && gps_failed_;
  tick.mission_started = script_.mission_started();
  tick.collided = bench_.world().collides(truth.p_enu + Eigen::Vector3d(0, 0, 0.05));
  tick.landing = bench_.autopilot().mode() == drivers::FlightMode::kLand;
  tick.landed = truth.landed;
  tick.touchdown_speed_mps = truth.touchdown_speed_mps;
  tick.p_enu = truth.p_enu;
  judge_.on_tick(tick);
}

void LockstepMission::print_progress(int64_t t) {
  if (!options_.progress || t < next_progress_) {
    return;
  }
  next_progress_ += 10 * kNsPerSecond;
  const VehicleTruth& truth = bench_.vehicle().truth();
  std::printf(
      "[%7.2f s] %-10s at (%6.1f, %6.1f, %5.1f) m, %4.0f m to home on the route, "
      "%zu keyframes mapped, %.1f s wall\n",
      ns_to_seconds(t), control::to_string(body_.state()), truth.p_enu.x(), truth.p_enu.y(),
      truth.p_enu.z(), report_.status.distance_to_home_m, perception_->graph().vertex_count(),
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count());
  std::fflush(stdout);
}

MissionOutcome LockstepMission::conclude() {
  if (fsize_limited_) {
    set_file_size_limit(false);
  }
  conclude_mission(judge_, map_dir_, sc_.return_altitude_offset_m, faults_, rec_);
  rec_.ground_bytes_out = ground_.stats().bytes_out;
  rec_.ground_commands = ground_.stats().commands_accepted;
  rec_.ground_rejected = ground_.stats().rejected;
  control_recorder_.stop();
  perception_recorder_.stop();
  for (const auto* r : {&control_recorder_, &perception_recorder_}) {
    std::printf("mission: flight log %s: %llu records, %llu dropped\n", r->path().c_str(),
                static_cast<unsigned long long>(r->written()),
                static_cast<unsigned long long>(r->dropped()));
  }
  rec_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  outcome_.report_json =
      write_report(sc_, rec_, bench_.world().containers(), options_.out_dir, outcome_.pass);
  return outcome_;
}

}  // namespace

MissionOutcome run_lockstep_mission(const Scenario& sc, const MissionOptions& options) {
  return LockstepMission(sc, options).run();
}

}  // namespace homeward::hil
