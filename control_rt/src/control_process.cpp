#include "homeward/control_rt/control_process.hpp"

#include <spdlog/spdlog.h>

#include <memory>
#include <thread>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/common/latest_value.hpp"
#include "homeward/common/spsc_ring.hpp"
#include "homeward/control_rt/control_loop_body.hpp"
#include "homeward/control_rt/ground_command_relay.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/control_rt/signing_timestamp_file.hpp"
#include "homeward/control_rt/vehicle_state_builder.hpp"
#include "homeward/drivers/autopilot/autopilot_driver.hpp"
#include "homeward/drivers/gimbal/gimbal_driver.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::control {

void ControlProcess::restore_ground_timestamp(GroundLink& ground) const {
  const std::string path = config_.ground.key_file + ".timestamp";
  try {
    if (const auto t = read_signing_timestamp(path)) {
      ground.restore_signing_timestamp(*t + kSigningRestoreMargin);
      spdlog::info("control: ground link signing timestamp restored from {}", path);
    }
  } catch (const std::exception& e) {
    spdlog::warn("control: {} (signing from the clock)", e.what());
  }
}

void ControlProcess::store_ground_timestamp(const GroundLink& ground) const {
  try {
    write_signing_timestamp(config_.ground.key_file + ".timestamp", ground.signing_timestamp());
  } catch (const std::exception& e) {
    spdlog::warn("control: {}", e.what());
  }
}

RtLoopOptions ControlProcess::loop_options() const {
  RtLoopOptions options;
  options.rate_hz = config_.rt.rate_hz;
  options.priority = config_.rt.priority;
  options.cpu = config_.rt.cpu;
  options.lock_memory = config_.rt.lock_memory;
  options.prefault_stack_kib = config_.rt.prefault_stack_kib;
  return options;
}

std::unique_ptr<GroundLink> ControlProcess::open_ground(
    std::unique_ptr<drivers::UdpSocket>& socket) const {
  if (config_.ground.key_file.empty()) {
    return nullptr;
  }
  auto ground = std::make_unique<GroundLink>(
      config_.ground, drivers::mavlink::read_signing_key_file(config_.ground.key_file));
  socket = std::make_unique<drivers::UdpSocket>(config_.ground.bind);
  if (!config_.ground.ground.empty()) {
    socket->set_peer(config_.ground.ground);
  }
  spdlog::info("control: ground link on udp {} (signed)", config_.ground.bind);
  restore_ground_timestamp(*ground);
  return ground;
}

int ControlProcess::run(const std::atomic<bool>& stop) {
  drivers::AutopilotDriver autopilot(config_.autopilot);
  std::unique_ptr<drivers::GimbalDriver> gimbal;
  try {
    gimbal = std::make_unique<drivers::GimbalDriver>(config_.gimbal);
  } catch (const std::exception& e) {
    // Flying without gimbal control is still flying: the safety monitor sees it offline.
    spdlog::error("control: gimbal bus unavailable: {}; the gimbal will be reported offline",
                  e.what());
  }
  autopilot.start();
  if (gimbal) {
    gimbal->start();
  }
  ControlLoopBody body(config_, autopilot, gimbal.get());
  const auto recorder = flightlog::FlightRecorder::start_in(
      config_.flight_log_dir, "homeward-control", ControlLog::topics());
  std::unique_ptr<ControlLog> log;
  if (recorder) {
    log = std::make_unique<ControlLog>(*recorder);
    body.set_log(log.get());
    spdlog::info("control: flight log {}", recorder->path());
  }
  RtLoop loop(loop_options(), body);
  body.attach(loop);
  loop.start();
  serve(stop, loop, body, autopilot, gimbal.get());
  loop.stop();
  if (recorder) {
    recorder->stop();
    spdlog::info("control: flight log {}: {} records, {} dropped", recorder->path(),
                 recorder->written(), recorder->dropped());
  }
  stats_ = loop.stats();
  if (gimbal) {
    gimbal->stop();
  }
  autopilot.stop();
  spdlog::info("control: stopped after {} cycles, {} deadline misses, wake-up p99 {:.0f} us",
               stats_.cycles, stats_.deadline_misses, stats_.wakeup.percentile_us(0.99));
  return 0;
}

// The helper thread's work, on the thread that called run(): publish and log, and serve the
// ground link. Ground commands go out on the OperatorCommand topic, so that the loop and
// perception see them as they see any operator's; a ground heartbeat is a kNone command (it
// feeds the loop's operator-link watchdog).
class ControlProcess::Helper {
 public:
  Helper(const ControlConfig& config, std::unique_ptr<GroundLink> ground,
         std::unique_ptr<drivers::UdpSocket> socket, drivers::AutopilotDriver& autopilot)
      : config_(config),
        ground_(std::move(ground)),
        socket_(std::move(socket)),
        autopilot_(autopilot),
        status_period_ns_(static_cast<int64_t>(1e9 / config.mission.status_rate_hz)),
        start_ns_(monotonic_now_ns()) {}

  void log_transitions(ControlLoopBody& body) {
    if (const uint64_t dropped = body.transitions_dropped(); dropped != transitions_dropped_) {
      spdlog::error(
          "control: {} state transitions not logged (more than one cycle or the log "
          "ring holds); the status still carries the state",
          dropped - transitions_dropped_);
      transitions_dropped_ = dropped;
    }
    Transition t;
    while (body.take_transition(t)) {
      spdlog::info("control: {} -> {}: {}{}{} (t = {:.3f} s)", to_string(t.from), to_string(t.to),
                   to_string(t.cause), t.requested != FlightMode::kUnknown ? ", requests " : "",
                   t.requested != FlightMode::kUnknown ? to_string(t.requested) : "",
                   ns_to_seconds(t.t_ns - start_ns_));
      if (ground_) {
        ground_->on_transition(t, t.t_ns);
      }
    }
  }

  void serve_ground(const ControlProcess& process) {
    if (!ground_) {
      return;
    }
    const int64_t now = monotonic_now_ns();
    for (std::size_t n; (n = socket_->receive(ground_in_, sizeof(ground_in_))) > 0;) {
      ground_->on_bytes(ground_in_, n, now);
    }
    relay_ground_commands(*ground_, now, ground_heard_ns_, [&](const ipc::OperatorCommand& c) {
      command_pub_.publish_copy(c);
      if (c.type != ipc::CommandType::kNone) {
        spdlog::info("control: ground command {}", static_cast<int>(c.type));
      }
    });
    relay_mission();
    if (have_report_) {
      ground_->set_status(GroundStatus{latest_.status, latest_.phase, latest_.localized,
                                       latest_.inliers, latest_.autopilot.parameters,
                                       latest_.firmware});
    }
    ground_out_.clear();
    ground_->produce(now, ground_out_);
    socket_->send(ground_out_.data(), ground_out_.size());
    if (now >= next_timestamp_store_ns_) {
      process.store_ground_timestamp(*ground_);
      next_timestamp_store_ns_ = now + 5 * kNsPerSecond;
    }
  }

  void publish(ControlLoopBody& body) {
    if (body.take_report(latest_)) {
      have_report_ = true;
      const drivers::AutopilotDriverStats io = autopilot_.stats();
      latest_.status.command_to_wire_p50_us = static_cast<uint32_t>(io.command_to_wire_p50_us);
      latest_.status.command_to_wire_p99_us = static_cast<uint32_t>(io.command_to_wire_p99_us);
      latest_.status.command_to_wire_max_us = static_cast<uint32_t>(io.command_to_wire_max_us);
      log_link_problems(latest_.autopilot);
      log_serial_port(io.serial);
      log_map_storage(latest_.status);
      log_firmware_parameters(latest_);
      vehicle_pub_.publish_copy(make_vehicle_state(
          latest_.status, latest_.autopilot, latest_.gimbal, config_.mount, monotonic_now_ns()));
    }
    const int64_t now = monotonic_now_ns();
    if (have_report_ && now >= next_status_ns_) {
      status_pub_.publish_copy(latest_.status);
      next_status_ns_ = now + status_period_ns_;
    }
  }

  GroundLink* ground() { return ground_.get(); }

 private:
  // Frames the autopilot driver would not use, said once when they begin and then whenever
  // their count has grown tenfold: an operator reads a cause, not a flood.
  void log_link_problems(const drivers::AutopilotTelemetry& a) {
    if (grew_tenfold(a.frames_foreign, foreign_logged_)) {
      spdlog::warn(
          "control: {} frames from another component on the autopilot's system id "
          "ignored (only component {} speaks for the autopilot)",
          a.frames_foreign, config_.autopilot.target_component);
    }
    if (grew_tenfold(a.frames_nonfinite, nonfinite_logged_)) {
      spdlog::warn("control: {} autopilot messages with a NaN or Inf dropped", a.frames_nonfinite);
    }
  }
  // The autopilot's serial device lost (a pulled cable: the I/O thread's read failed) and
  // opened again, once each time: the I/O thread cannot log, its counts say it.
  void log_serial_port(const drivers::SerialStats& s) {
    if (s.disconnects > serial_disconnects_logged_) {
      spdlog::warn("control: autopilot serial port {} lost; reopening it every 0.5 s",
                   config_.autopilot.device);
    }
    if (s.opens > serial_opens_logged_ && serial_opens_logged_ > 0) {
      spdlog::info("control: autopilot serial port {} open again", config_.autopilot.device);
    }
    serial_disconnects_logged_ = s.disconnects;
    serial_opens_logged_ = s.opens;
  }
  // Once, when perception's map stops reaching the disk: in flight it goes on in memory, and
  // what is durable is what a power cut would leave.
  void log_map_storage(const ipc::ControlStatus& st) {
    if (st.map_storage_failed != 0 && !storage_failure_logged_) {
      spdlog::warn(
          "control: perception's map storage failed: {} of {} vertices on disk; the map goes "
          "on in memory",
          st.map_vertices_durable, st.map_vertices);
      storage_failure_logged_ = true;
    }
  }
  // Once per reading of the firmware's parameters: the values and where each came from, and
  // what refuses a flight.
  void log_firmware_parameters(const LoopReport& r) {
    if (r.firmware.verdict == FirmwareVerdict::kPending || r.autopilot.parameters.count == 0 ||
        r.autopilot.parameters.generation == parameters_logged_) {
      return;
    }
    parameters_logged_ = r.autopilot.parameters.generation;
    char values[256];
    describe_parameters(r.autopilot.parameters, values, sizeof(values));
    spdlog::info("control: firmware parameters read from the autopilot: {}", values);
    if (r.firmware.missing[0] != '\0') {
      spdlog::warn("control: firmware parameters never answered, configured values used: {}",
                   r.firmware.missing);
    }
    if (r.firmware.verdict == FirmwareVerdict::kUnfit) {
      spdlog::error("control: start-mission and learn refused: {}", r.firmware.problem);
    }
  }
  // True (and `logged` moved on to `count`) when a count first rises above 0 or reaches ten
  // times the value last logged.
  static bool grew_tenfold(uint64_t count, uint64_t& logged) {
    if (count == 0 || count < 10 * logged) {
      return false;
    }
    logged = count;
    return true;
  }

  // A waypoint mission from the ground goes on to the autopilot through its driver (the
  // mission protocol again, on the serial link); the outcome goes back to the ground.
  void relay_mission() {
    if (ground_->take_mission(*mission_)) {
      if (autopilot_.push_mission(*mission_)) {
        uploading_items_ = mission_->count;
        spdlog::info("control: mission of {} items from the ground, uploading to the autopilot",
                     uploading_items_);
      } else {
        spdlog::warn("control: mission from the ground dropped: an upload is still queued");
        ground_->on_mission_result(drivers::mission::kResultDenied, mission_->count);
      }
    }
    uint8_t result = 0;
    if (autopilot_.take_mission_result(result)) {
      spdlog::info("control: autopilot mission upload: {}", drivers::mission::result_name(result));
      ground_->on_mission_result(result, uploading_items_);
    }
  }

  const ControlConfig& config_;
  std::unique_ptr<GroundLink> ground_;
  std::unique_ptr<drivers::UdpSocket> socket_;
  drivers::AutopilotDriver& autopilot_;
  ipc::Publisher<ipc::VehicleState> vehicle_pub_{ipc::topics::kVehicleState};
  ipc::Publisher<ipc::ControlStatus> status_pub_{ipc::topics::kControlStatus};
  ipc::Publisher<ipc::OperatorCommand> command_pub_{ipc::topics::kOperatorCommand};
  std::vector<uint8_t> ground_out_;
  std::unique_ptr<drivers::mission::Mission> mission_ =
      std::make_unique<drivers::mission::Mission>();
  uint16_t uploading_items_ = 0;
  uint8_t ground_in_[2048];
  int64_t ground_heard_ns_ = 0;
  int64_t next_timestamp_store_ns_ = 0;
  const int64_t status_period_ns_;
  int64_t next_status_ns_ = 0;
  LoopReport latest_;
  bool have_report_ = false;
  uint64_t foreign_logged_ = 0, nonfinite_logged_ = 0;
  uint64_t serial_disconnects_logged_ = 0, serial_opens_logged_ = 0;
  bool storage_failure_logged_ = false;
  uint32_t parameters_logged_ = 0;  // the generation of the firmware parameters last logged
  uint64_t transitions_dropped_ = 0;
  const int64_t start_ns_;
};

namespace {

// One line for each driver's I/O thread once it has set itself up: real time or not.
void report_io_thread(const char* name, int io_realtime, int priority, bool& reported) {
  if (reported || io_realtime == 0) {
    return;
  }
  reported = true;
  if (io_realtime > 0) {
    spdlog::info("control: {} I/O thread at SCHED_FIFO {}", name, priority);
  } else if (priority > 0) {
    spdlog::warn(
        "control: {} I/O thread got no SCHED_FIFO {}: command-to-wire latency is not "
        "bounded",
        name, priority);
  }
}

}  // namespace

void ControlProcess::serve(const std::atomic<bool>& stop, const RtLoop& loop, ControlLoopBody& body,
                           drivers::AutopilotDriver& autopilot,
                           const drivers::GimbalDriver* gimbal) {
  std::unique_ptr<drivers::UdpSocket> socket;
  auto ground = open_ground(socket);
  Helper helper(config_, std::move(ground), std::move(socket), autopilot);
  bool warned = false;
  bool autopilot_reported = false;
  bool gimbal_reported = gimbal == nullptr;
  while (!stop.load()) {
    report_io_thread("autopilot", autopilot.io_realtime(), config_.autopilot.io_priority,
                     autopilot_reported);
    if (gimbal != nullptr) {
      report_io_thread("gimbal", gimbal->io_realtime(), config_.gimbal.io_priority,
                       gimbal_reported);
    }
    if (!warned && !loop.warning().empty()) {
      if (config_.rt.allow_non_rt) {
        spdlog::warn("control: {}(flying anyway: --allow-non-rt)", loop.warning());
      } else {
        spdlog::error(
            "control: {}learn, return and take-authority will be denied (see "
            "homeward-control --check; --allow-non-rt on a bench only)",
            loop.warning());
      }
      warned = true;
    }
    helper.log_transitions(body);
    helper.serve_ground(*this);
    helper.publish(body);
    timespec ts{0, 10'000'000};  // 100 Hz: VehicleState at the loop's rate up to that
    nanosleep(&ts, nullptr);
  }
  if (helper.ground() != nullptr) {
    store_ground_timestamp(*helper.ground());
  }
}

}  // namespace homeward::control
