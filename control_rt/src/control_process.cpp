#include "homeward/control_rt/control_process.hpp"

#include <spdlog/spdlog.h>

#include <memory>
#include <thread>
#include <vector>

#include "homeward/common/camera_mount.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/common/latest_value.hpp"
#include "homeward/common/spsc_ring.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/control_rt/signing_timestamp_file.hpp"
#include "homeward/control_rt/vehicle_state_builder.hpp"
#include "homeward/drivers/autopilot/autopilot_driver.hpp"
#include "homeward/drivers/gimbal/gimbal_driver.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::control {
namespace {

// What the loop hands the helper thread each cycle (latest value wins).
struct LoopReport {
  ipc::ControlStatus status;
  ipc::Phase phase = ipc::Phase::kIdle;  // of the newest snapshot, for the ground link
  bool localized = false;
  uint32_t inliers = 0;
  drivers::AutopilotTelemetry autopilot;
  drivers::GimbalState gimbal;
};

}  // namespace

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

  ipc::Subscriber<ipc::LocalizationSnapshot> snapshots(ipc::topics::kLocalizationSnapshot,
                                                       ipc::SubscriberOptions{.queue_capacity = 4});
  ipc::Subscriber<ipc::OperatorCommand> commands(ipc::topics::kOperatorCommand,
                                                 ipc::SubscriberOptions{.queue_capacity = 32});

  ControlCore core(config_);
  LatestValue<LoopReport> reports;
  SpscRing<Transition, 64> transitions;

  // Everything the loop touches is allocated here, before the first cycle.
  auto snapshot = std::make_unique<ipc::LocalizationSnapshot>();
  drivers::AutopilotTelemetry telemetry;
  drivers::GimbalState gimbal_state;
  std::array<ipc::OperatorCommand, 8> command_buffer{};
  int64_t operator_heard_ns = 0;
  bool have_snapshot = false;
  ControlOutputs out;
  LoopReport report;

  RtLoopOptions options;
  options.rate_hz = config_.rt.rate_hz;
  options.priority = config_.rt.priority;
  options.cpu = config_.rt.cpu;
  options.lock_memory = config_.rt.lock_memory;
  options.prefault_stack_kib = config_.rt.prefault_stack_kib;
  // The loop's own wake-up statistics, read on the loop thread (which writes them) once a
  // second and carried in ControlStatus for the operator and the bench's report.
  RtLoop* loop_ptr = nullptr;
  uint32_t wake_p50 = 0, wake_p99 = 0, wake_max = 0, compute_p99 = 0;
  uint64_t wake_cycles = 0;
  RtLoop loop(options, [&](int64_t now, int64_t) {
    if (loop_ptr != nullptr && ++wake_cycles % 50 == 0) {
      const RtLoopStats& st = loop_ptr->stats();
      wake_p50 = static_cast<uint32_t>(st.wakeup.percentile_us(0.50));
      wake_p99 = static_cast<uint32_t>(st.wakeup.percentile_us(0.99));
      wake_max = static_cast<uint32_t>(st.wakeup.max_us());
      compute_p99 = static_cast<uint32_t>(st.compute.percentile_us(0.99));
    }
    ControlInputs in;
    in.now_ns = now;
    in.snapshot_new = snapshots.take_latest(*snapshot);
    have_snapshot = have_snapshot || in.snapshot_new;
    in.snapshot = have_snapshot ? snapshot.get() : nullptr;
    std::size_t n = 0;
    while (n < command_buffer.size() &&
           commands.take([&](const ipc::OperatorCommand& c) { command_buffer[n++] = c; })) {
    }
    if (n > 0) {
      operator_heard_ns = now;
    }
    in.commands = command_buffer.data();
    in.command_count = n;
    in.operator_heard_ns = operator_heard_ns;
    autopilot.latest_telemetry(telemetry);
    in.autopilot = &telemetry;
    if (gimbal) {
      gimbal->latest_state(gimbal_state);
      in.gimbal = &gimbal_state;
    }
    drivers::ModeResult result;
    const bool have_result = autopilot.take_mode_result(result);
    in.mode_result = have_result ? &result : nullptr;

    core.step(in, out);

    if (out.send_setpoint) {
      autopilot.push_setpoint(out.setpoint);
    }
    if (out.request_mode) {
      autopilot.push_mode_request(out.mode);
    }
    if (out.send_gimbal && gimbal) {
      gimbal->push_command(out.gimbal);
    }
    for (std::size_t i = 0; i < out.transition_count; ++i) {
      transitions.try_push(out.transitions[i]);
    }
    report.status = out.status;
    report.phase = have_snapshot ? snapshot->phase : ipc::Phase::kIdle;
    report.localized = have_snapshot && snapshot->localized;
    report.inliers = have_snapshot ? snapshot->localization_inliers : 0;
    report.status.wakeup_p50_us = wake_p50;
    report.status.wakeup_p99_us = wake_p99;
    report.status.wakeup_max_us = wake_max;
    report.status.compute_p99_us = compute_p99;
    report.status.deadline_misses = loop_ptr != nullptr ? loop_ptr->stats().deadline_misses : 0;
    report.autopilot = telemetry;
    report.gimbal = gimbal_state;
    reports.write(report);
  });
  loop_ptr = &loop;
  loop.start();

  // The helper thread's work, here on the calling thread: publish and log, and serve the
  // ground link. Ground commands go out on the OperatorCommand topic, so that the loop and
  // perception see them as they see any operator's; a ground heartbeat is a kNone command (it
  // feeds the loop's operator-link watchdog).
  ipc::Publisher<ipc::VehicleState> vehicle_pub(ipc::topics::kVehicleState);
  ipc::Publisher<ipc::ControlStatus> status_pub(ipc::topics::kControlStatus);
  ipc::Publisher<ipc::OperatorCommand> command_pub(ipc::topics::kOperatorCommand);
  std::unique_ptr<drivers::UdpSocket> ground_socket;
  std::unique_ptr<GroundLink> ground;
  if (!config_.ground.key_file.empty()) {
    ground = std::make_unique<GroundLink>(config_.ground, read_key_file(config_.ground.key_file));
    ground_socket = std::make_unique<drivers::UdpSocket>(config_.ground.bind);
    if (!config_.ground.ground.empty()) {
      ground_socket->set_peer(config_.ground.ground);
    }
    spdlog::info("control: ground link on udp {} (signed)", config_.ground.bind);
    restore_ground_timestamp(*ground);
  }
  std::vector<uint8_t> ground_out;
  auto ground_mission = std::make_unique<drivers::mission::Mission>();
  uint16_t uploading_items = 0;
  uint8_t ground_in[2048];
  int64_t ground_heard = 0;
  int64_t next_timestamp_store = 0;
  const int64_t status_period = static_cast<int64_t>(1e9 / config_.mission.status_rate_hz);
  int64_t next_status = 0;
  bool warned = false;
  LoopReport latest;
  bool have_report = false;
  const int64_t start = monotonic_now_ns();
  while (!stop.load()) {
    if (!warned && !loop.warning().empty()) {
      spdlog::warn("control: {}", loop.warning());
      warned = true;
    }
    Transition t;
    while (transitions.try_pop(t)) {
      spdlog::info("control: {} -> {}: {} (t = {:.3f} s)", to_string(t.from), to_string(t.to),
                   to_string(t.cause), ns_to_seconds(t.t_ns - start));
      if (ground) {
        ground->on_transition(t, t.t_ns);
      }
    }
    if (ground) {
      const int64_t now = monotonic_now_ns();
      for (std::size_t n; (n = ground_socket->receive(ground_in, sizeof(ground_in))) > 0;) {
        ground->on_bytes(ground_in, n, now);
      }
      ipc::OperatorCommand c;
      while (ground->take_command(c)) {
        command_pub.publish_copy(c);
        spdlog::info("control: ground command {}", static_cast<int>(c.type));
      }
      // A waypoint mission from the ground goes on to the autopilot through its driver (the
      // mission protocol again, on the serial link); the outcome goes back to the ground.
      if (ground->take_mission(*ground_mission)) {
        if (autopilot.push_mission(*ground_mission)) {
          uploading_items = ground_mission->count;
          spdlog::info("control: mission of {} items from the ground, uploading to the autopilot",
                       uploading_items);
        } else {
          spdlog::warn("control: mission from the ground dropped: an upload is still queued");
          ground->on_mission_result(drivers::mission::kResultDenied, ground_mission->count);
        }
      }
      uint8_t mission_result = 0;
      if (autopilot.take_mission_result(mission_result)) {
        spdlog::info("control: autopilot mission upload: {}",
                     drivers::mission::result_name(mission_result));
        ground->on_mission_result(mission_result, uploading_items);
      }
      if (ground->stats().last_heard_ns != ground_heard) {
        ground_heard = ground->stats().last_heard_ns;
        ipc::OperatorCommand hb;
        hb.type = ipc::CommandType::kNone;
        hb.t_ns = now;
        command_pub.publish_copy(hb);
      }
      if (have_report) {
        ground->set_status(
            GroundStatus{latest.status, latest.phase, latest.localized, latest.inliers});
      }
      ground_out.clear();
      ground->produce(now, ground_out);
      ground_socket->send(ground_out.data(), ground_out.size());
      if (now >= next_timestamp_store) {
        store_ground_timestamp(*ground);
        next_timestamp_store = now + 5 * kNsPerSecond;
      }
    }
    if (reports.read(latest)) {
      have_report = true;
      vehicle_pub.publish_copy(make_vehicle_state(latest.status, latest.autopilot, latest.gimbal,
                                                  config_.mount, monotonic_now_ns()));
    }
    const int64_t now = monotonic_now_ns();
    if (have_report && now >= next_status) {
      status_pub.publish_copy(latest.status);
      next_status = now + status_period;
    }
    timespec ts{0, 10'000'000};  // 100 Hz: VehicleState at the loop's rate up to that
    nanosleep(&ts, nullptr);
  }
  loop.stop();
  if (ground) {
    store_ground_timestamp(*ground);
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

}  // namespace homeward::control
