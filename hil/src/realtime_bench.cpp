#include "homeward/hil/realtime_bench.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/can/can_transport.hpp"
#include "homeward/drivers/can/userspace_can_bus.hpp"
#include "homeward/drivers/serial/serial_port.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/hil/bench_truth.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/lockstep_mission.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::hil {

namespace {

constexpr int64_t kStepNs = 2 * kNsPerMs;

void sleep_until(int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / kNsPerSecond), static_cast<long>(t_ns % kNsPerSecond)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

int run_realtime_bench(const Scenario& sc, const RealtimeBenchOptions& opt,
                       const std::atomic<bool>& stop, RealtimeBenchStats& stats) {
  Bench bench(sc, opt.mount, !opt.mission_from_operator);
  FaultInjector faults(sc.faults);
  drivers::PseudoTerminal pty = drivers::open_pseudo_terminal();
  fcntl(pty.master_fd, F_SETFL, fcntl(pty.master_fd, F_GETFL) | O_NONBLOCK);
  std::error_code ec;
  std::filesystem::remove(opt.pty_link, ec);
  std::filesystem::create_symlink(pty.slave_path, opt.pty_link);
  std::unique_ptr<drivers::UserspaceCanHub> hub;
  if (opt.host_can_hub && opt.can_bus.rfind("ucan:", 0) == 0) {
    hub = std::make_unique<drivers::UserspaceCanHub>(opt.can_bus.substr(5));
  }
  std::unique_ptr<drivers::CanTransport> can = drivers::open_can_transport(opt.can_bus);
  std::printf("homeward-hil: autopilot on %s (%s), gimbal on %s, camera %dx%d at %.0f Hz\n",
              opt.pty_link.c_str(), pty.slave_path.c_str(), opt.can_bus.c_str(), sc.camera.width,
              sc.camera.height, sc.camera.rate_hz);
  std::fflush(stdout);

  ipc::Publisher<ipc::StereoFrame> frame_pub(ipc::topics::kStereoFrame);
  ipc::Publisher<BenchTruth> truth_pub(topics::kBenchTruth);
  std::mutex mutex;  // the bench's state, between the physics and the camera threads
  const int64_t start = monotonic_now_ns();
  std::vector<double> render_ms;  // the camera thread's only
  std::atomic<uint64_t> frames_rendered{0};

  std::thread camera([&] {
    const int64_t period = static_cast<int64_t>(1e9 / sc.camera.rate_hz);
    int64_t next = start + period;
    uint64_t sequence = 0;
    auto last = std::make_unique<ipc::StereoFrame>();  // camera_freeze repeats it
    bool have_last = false;
    while (!stop.load()) {
      sleep_until(next);
      const int64_t t = monotonic_now_ns();
      next += period;
      if (t > next) {
        next = t + period;  // never queue up renders behind a stall
      }
      Transform T;
      Eigen::Vector3d v;
      {
        std::lock_guard<std::mutex> lock(mutex);
        T = bench.T_world_sensor();
        v = bench.vehicle().truth().v_enu;
      }
      const int64_t tb = t - start;
      if (faults.camera_drop(tb)) {
        continue;
      }
      frame_pub.publish([&](ipc::StereoFrame& f) {
        if (faults.camera_freeze(tb) && have_last) {
          std::memcpy(f.left, last->left, last->pixels());
          std::memcpy(f.right, last->right, last->pixels());
          f.width = last->width;
          f.height = last->height;
          f.calibration = last->calibration;
          f.sequence = sequence++;
        } else {
          bench.render_from(T, v, t, sequence++, f);
          std::memcpy(last.get(), &f, sizeof(ipc::StereoFrame));
          have_last = true;
        }
        if (faults.camera_black(tb)) {
          blacken(f);
        }
        // The capture time is when the pose was taken; rendering is the sensor's readout.
        f.t_ns = t;
      });
      render_ms.push_back(static_cast<double>(monotonic_now_ns() - t) / 1e6);
      frames_rendered.fetch_add(1, std::memory_order_relaxed);
    }
  });

  std::vector<uint8_t> out;
  std::vector<uint8_t> incoming;
  ipc::Subscriber<ipc::ControlStatus> statuses(ipc::topics::kControlStatus,
                                               ipc::SubscriberOptions{.queue_capacity = 16});
  bool return_seen = false;
  uint8_t in[4096];
  std::vector<can_frame> can_out;
  bool gps_failed = false;
  int64_t mission_done = -1;
  std::size_t events_seen = 0;
  uint64_t step = 0;
  for (int64_t next = start + kStepNs; !stop.load(); next += kStepNs, ++step) {
    sleep_until(next);
    const int64_t now = monotonic_now_ns();
    if (now - next > kStepNs) {
      ++stats.physics_overruns;
    }
    const int64_t t = next - start;  // the scenario's clock: 0 at the bench's start
    std::lock_guard<std::mutex> lock(mutex);
    faults.apply(t, bench);
    bench.step(next, ns_to_seconds(kStepNs));
    while (statuses.take([&](const ipc::ControlStatus& st) {
      if (st.state == ipc::ControlState::kReturn && !return_seen) {
        return_seen = true;
        faults.on_return_started(t);
      }
    })) {
    }
    if (!gps_failed && faults.gps_lost_early(t)) {
      bench.autopilot().set_gps_available(false, next);
      gps_failed = true;
    }
    const bool link_down = faults.serial_cut(t);
    for (ssize_t n; (n = ::read(pty.master_fd, in, sizeof(in))) > 0;) {
      incoming.assign(in, in + n);
      faults.disturb_serial(t, incoming);
      if (!link_down) {
        bench.autopilot().receive(incoming.data(), incoming.size(), next);
      }
    }
    out.clear();
    bench.autopilot().transmit(next, bench.vehicle().truth(), out);
    faults.disturb_serial(t, out);
    if (!link_down && !out.empty() && ::write(pty.master_fd, out.data(), out.size()) < 0 &&
        errno != EAGAIN) {
      std::fprintf(stderr, "homeward-hil: pty write: %s\n", std::strerror(errno));
    }
    const bool bus_up = !faults.can_silent(t);
    can_out.clear();
    bench.gimbal_node().transmit(next, can_out);
    can_frame noise[1];
    const int noise_count = faults.can_garbage(t, noise, 1);
    for (int i = 0; i < noise_count; ++i) {
      can->send(noise[i]);
    }
    for (const auto& f : can_out) {
      if (bus_up) {
        can->send(f);
      }
    }
    can_frame f;
    while (can->receive(f, 0) > 0) {
      if (bus_up) {
        bench.gimbal_node().receive(f, next);
      }
    }
    // GPS fails on the scenario's cue.
    if (!gps_failed && sc.return_control == "visual") {
      if (sc.gps_failure_at_route_end && bench.autopilot().mission_complete()) {
        mission_done = mission_done < 0 ? t : mission_done;
        if (t - mission_done >= kNsPerSecond) {
          bench.autopilot().set_gps_available(false, next);
          gps_failed = true;
        }
      } else if (!sc.gps_failure_at_route_end && sc.gps_failure_at_s >= 0.0 &&
                 t >= seconds_to_ns(sc.gps_failure_at_s)) {
        bench.autopilot().set_gps_available(false, next);
        gps_failed = true;
      }
    }
    if (step % 10 == 0) {
      const auto& truth = bench.vehicle().truth();
      const auto& events = bench.autopilot().events();
      truth_pub.publish([&](BenchTruth& b) {
        b = BenchTruth{};
        b.t_ns = next;
        b.start_ns = start;
        b.autopilot_mode = static_cast<uint8_t>(bench.autopilot().mode());
        b.gps_ok = bench.autopilot().gps_available();
        b.armed = bench.autopilot().armed();
        b.landed = truth.landed;
        b.mission_complete = bench.autopilot().mission_complete();
        b.in_failsafe = bench.autopilot().in_failsafe();
        b.mode_commands = static_cast<uint32_t>(bench.autopilot().mode_commands());
        b.collided = bench.world().collides(truth.p_enu + Eigen::Vector3d(0, 0, 0.05));
        for (int i = 0; i < 3; ++i) {
          b.p_enu[i] = truth.p_enu[i];
          b.v_enu[i] = truth.v_enu[i];
        }
        b.rpy[0] = truth.roll;
        b.rpy[1] = truth.pitch;
        b.rpy[2] = truth.yaw;
        const Eigen::Quaterniond q(bench.T_world_sensor().C());
        b.q_world_sensor[0] = q.w();
        b.q_world_sensor[1] = q.x();
        b.q_world_sensor[2] = q.y();
        b.q_world_sensor[3] = q.z();
        b.gimbal_joints[0] = bench.gimbal().joints().roll;
        b.gimbal_joints[1] = bench.gimbal().joints().pitch;
        b.gimbal_joints[2] = bench.gimbal().joints().yaw;
        b.touchdown_speed_mps = truth.touchdown_speed_mps;
        b.frames_rendered = frames_rendered.load(std::memory_order_relaxed);
        for (; events_seen < events.size() && b.event_count < 2; ++events_seen) {
          const auto& e = events[events_seen];
          std::snprintf(b.events[b.event_count], BenchTruth::kEventText, "%s", e.text.c_str());
          b.event_failsafe[b.event_count] = e.failsafe ? 1 : 0;
          ++b.event_count;
          std::printf("[%7.2f s] autopilot: %s\n", ns_to_seconds(t), e.text.c_str());
          std::fflush(stdout);
        }
      });
    }
  }
  camera.join();
  std::filesystem::remove(opt.pty_link, ec);
  drivers::close_pseudo_terminal(pty);
  std::sort(render_ms.begin(), render_ms.end());
  stats.frames = render_ms.size();
  if (!render_ms.empty()) {
    stats.render_p50_ms = render_ms[render_ms.size() / 2];
    stats.render_p99_ms = render_ms[std::min(render_ms.size() - 1, render_ms.size() * 99 / 100)];
  }
  return 0;
}

}  // namespace homeward::hil
