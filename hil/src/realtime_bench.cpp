#include "homeward/hil/realtime_bench.hpp"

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
#include <stdexcept>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/can/can_transport.hpp"
#include "homeward/drivers/can/userspace_can_bus.hpp"
#include "homeward/drivers/serial/serial_port.hpp"
#include "homeward/hil/bench.hpp"
#include "homeward/hil/bench_truth.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/gps_failure_cue.hpp"
#include "homeward/hil/lockstep_mission.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::hil {

namespace {

constexpr int64_t kStepNs = 2 * kNsPerMs;

// A link to a pseudo-terminal's slave (/dev/pts/N): what the bench leaves at --pty-link.
bool is_pty_link(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path target = std::filesystem::read_symlink(path, ec);
  return !ec && target.string().rfind("/dev/pts/", 0) == 0;
}

void sleep_until(int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / kNsPerSecond), static_cast<long>(t_ns % kNsPerSecond)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// homeward-hil's two threads around one Bench: the physics and devices at 500 Hz (the
// autopilot on the pty's master, the gimbal on the CAN transport, the truth at 50 Hz), the
// camera at its rate. The mutex guards the bench's state between them.
class RealtimeBench {
 public:
  RealtimeBench(const Scenario& sc, const RealtimeBenchOptions& opt, RealtimeBenchStats& stats);
  ~RealtimeBench();
  RealtimeBench(const RealtimeBench&) = delete;
  RealtimeBench& operator=(const RealtimeBench&) = delete;

  void run(const std::atomic<bool>& stop);

 private:
  void camera_loop(const std::atomic<bool>& stop);
  void publish_frame(int64_t t, const Transform& T, const Eigen::Vector3d& v);
  void physics_step(int64_t next, uint64_t step);
  void exchange_serial(int64_t t, int64_t next);
  void plug_serial();
  void unplug_serial();
  void exchange_can(int64_t t, int64_t next);
  void publish_truth(int64_t t, int64_t next);

  const Scenario& sc_;
  const RealtimeBenchOptions& opt_;
  RealtimeBenchStats& stats_;
  Bench bench_;
  FaultInjector faults_;
  drivers::PseudoTerminal pty_;
  std::unique_ptr<drivers::UserspaceCanHub> hub_;
  std::unique_ptr<drivers::CanTransport> can_;
  ipc::Publisher<ipc::StereoFrame> frame_pub_{ipc::topics::kStereoFrame};
  ipc::Publisher<BenchTruth> truth_pub_{topics::kBenchTruth};
  ipc::Subscriber<ipc::ControlStatus> statuses_{ipc::topics::kControlStatus,
                                                ipc::SubscriberOptions{.queue_capacity = 16}};
  std::mutex mutex_;  // the bench's state, between the physics and the camera threads
  int64_t start_ = 0;
  // The camera thread's.
  std::vector<double> render_ms_;
  uint64_t sequence_ = 0;
  std::unique_ptr<ipc::StereoFrame> last_ = std::make_unique<ipc::StereoFrame>();
  bool have_last_ = false;  // camera_freeze repeats the last frame
  std::atomic<uint64_t> frames_rendered_{0};
  // The physics thread's.
  std::vector<uint8_t> out_;
  std::vector<uint8_t> incoming_;
  std::vector<can_frame> can_out_;
  bool unplugged_ = false;  // serial_cut: the autopilot's pseudo-terminal is gone
  bool return_seen_ = false;
  bool mission_seen_ = false;
  bool gps_failed_ = false;
  GpsFailureCue gps_failure_cue_;
  std::size_t events_seen_ = 0;
};

RealtimeBench::RealtimeBench(const Scenario& sc, const RealtimeBenchOptions& opt,
                             RealtimeBenchStats& stats)
    : sc_(sc),
      opt_(opt),
      stats_(stats),
      bench_(sc, opt.mount, !opt.mission_from_operator, opt.autopilot_dir, BenchClock::kWallClock),
      faults_(sc.faults),
      gps_failure_cue_(sc) {
  faults_.count_start_from_mission();  // as in lockstep: SITL settles its EKF first
  if (!is_pty_link(opt.pty_link) &&
      std::filesystem::exists(std::filesystem::symlink_status(opt.pty_link))) {
    throw std::runtime_error(opt.pty_link +
                             ": is there and is not a link to a pseudo-terminal; the bench "
                             "replaces only its own stale link (give --pty-link another path)");
  }
  std::error_code ec;
  if (is_pty_link(opt.pty_link) &&
      std::filesystem::exists(std::filesystem::read_symlink(opt.pty_link, ec))) {
    throw std::runtime_error(opt.pty_link +
                             ": points at a pseudo-terminal that is open (another bench's?); the "
                             "bench replaces only a stale link (give --pty-link another path)");
  }
  // A stale link an earlier bench left (its pseudo-terminal gone with it), if any.
  std::filesystem::remove(opt.pty_link, ec);
  plug_serial();
  if (opt.host_can_hub && opt.can_bus.rfind("ucan:", 0) == 0) {
    hub_ = std::make_unique<drivers::UserspaceCanHub>(opt.can_bus.substr(5));
  }
  can_ = drivers::open_can_transport(opt.can_bus);
  spdlog::info("autopilot ({}) on {} ({}), gimbal on {}, camera {}x{} at {:.0f} Hz",
               bench_.autopilot().backend(), opt.pty_link, pty_.slave_path, opt.can_bus,
               sc.camera.width, sc.camera.height, sc.camera.rate_hz);
}

RealtimeBench::~RealtimeBench() { unplug_serial(); }

// The autopilot's cable plugged in: a fresh pseudo-terminal (its master non-blocking), its slave
// linked at --pty-link for homeward-control to open as its serial device.
void RealtimeBench::plug_serial() {
  pty_ = drivers::open_pseudo_terminal();
  std::filesystem::create_symlink(pty_.slave_path, opt_.pty_link);
}

// ... and pulled out, as a USB adapter is: both ends closed, so that the driver's next read
// fails (EIO) and its reopen finds no device until the cable is back.
void RealtimeBench::unplug_serial() {
  std::error_code ec;
  if (std::filesystem::read_symlink(opt_.pty_link, ec) == pty_.slave_path) {
    std::filesystem::remove(opt_.pty_link, ec);  // ours, and still pointing at our terminal
  }
  drivers::close_pseudo_terminal(pty_);
}

void RealtimeBench::run(const std::atomic<bool>& stop) {
  start_ = monotonic_now_ns();
  std::thread camera([&] { camera_loop(stop); });
  uint64_t step = 0;
  for (int64_t next = start_ + kStepNs; !stop.load(); next += kStepNs, ++step) {
    sleep_until(next);
    if (monotonic_now_ns() - next > kStepNs) {
      ++stats_.physics_overruns;
    }
    physics_step(next, step);
  }
  camera.join();
  std::sort(render_ms_.begin(), render_ms_.end());
  stats_.frames = render_ms_.size();
  if (!render_ms_.empty()) {
    stats_.render_p50_ms = render_ms_[render_ms_.size() / 2];
    stats_.render_p99_ms =
        render_ms_[std::min(render_ms_.size() - 1, render_ms_.size() * 99 / 100)];
  }
}

void RealtimeBench::camera_loop(const std::atomic<bool>& stop) {
  const int64_t period = static_cast<int64_t>(1e9 / sc_.camera.rate_hz);
  int64_t next = start_ + period;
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
      std::lock_guard<std::mutex> lock(mutex_);
      T = bench_.T_world_sensor();
      v = bench_.vehicle().truth().v_enu;
    }
    if (faults_.camera_drop(t - start_)) {
      continue;
    }
    publish_frame(t, T, v);
    render_ms_.push_back(static_cast<double>(monotonic_now_ns() - t) / 1e6);
    frames_rendered_.fetch_add(1, std::memory_order_relaxed);
  }
}

void RealtimeBench::publish_frame(int64_t t, const Transform& T, const Eigen::Vector3d& v) {
  const int64_t tb = t - start_;
  frame_pub_.publish([&](ipc::StereoFrame& f) {
    if (faults_.camera_freeze(tb) && have_last_) {
      std::memcpy(f.left, last_->left, last_->pixels());
      std::memcpy(f.right, last_->right, last_->pixels());
      f.width = last_->width;
      f.height = last_->height;
      f.calibration = last_->calibration;
      f.sequence = sequence_++;
    } else {
      bench_.render_from(T, v, t, sequence_++, f);
      std::memcpy(last_.get(), &f, sizeof(ipc::StereoFrame));
      have_last_ = true;
    }
    if (faults_.camera_black(tb)) {
      blacken(f);
    }
    // The capture time is when the pose was taken; rendering is the sensor's readout.
    f.t_ns = t;
  });
}

void RealtimeBench::physics_step(int64_t next, uint64_t step) {
  const int64_t t = next - start_;  // the scenario's clock: 0 at the bench's start
  std::lock_guard<std::mutex> lock(mutex_);
  if (!mission_seen_ && bench_.autopilot().mode() == drivers::FlightMode::kMission) {
    mission_seen_ = true;
    faults_.on_mission_started(t);
  }
  faults_.apply(t, bench_);
  bench_.step(next, ns_to_seconds(kStepNs));
  while (statuses_.take([&](const ipc::ControlStatus& st) {
    // Anchored on control's own transition time, not on when this 10 Hz status came: the
    // runner's copy of the faults anchors on the same time, so both agree on when a fault is due.
    const int64_t entered = st.last_transition_t_ns != 0 ? st.last_transition_t_ns - start_ : t;
    if (st.state == ipc::ControlState::kLearn) {
      faults_.on_learn_started(entered);
    }
    if (st.state == ipc::ControlState::kReturn && !return_seen_) {
      return_seen_ = true;
      faults_.on_return_started(entered);
    }
  })) {
  }
  if (!gps_failed_ && faults_.gps_lost_early(t)) {
    bench_.autopilot().set_gps_available(false, next);
    faults_.on_gps_lost(t);
    gps_failed_ = true;
  }
  exchange_serial(t, next);
  exchange_can(t, next);
  // GPS fails on the scenario's cue.
  if (!gps_failed_ && sc_.return_control == "visual" &&
      gps_failure_cue_.due(t, bench_.autopilot().mission_complete())) {
    bench_.autopilot().set_gps_available(false, next);
    faults_.on_gps_lost(t);
    gps_failed_ = true;
  }
  if (step % 10 == 0) {
    publish_truth(t, next);
  }
}

void RealtimeBench::exchange_serial(int64_t t, int64_t next) {
  if (faults_.serial_cut(t) != unplugged_) {
    unplugged_ = !unplugged_;
    unplugged_ ? unplug_serial() : plug_serial();
    spdlog::info("[{:7.2f} s] bench: autopilot cable {}", ns_to_seconds(t),
                 unplugged_ ? "pulled out (pseudo-terminal closed)" : "plugged back in");
  }
  uint8_t in[4096];
  for (ssize_t n; !unplugged_ && (n = ::read(pty_.master_fd, in, sizeof(in))) > 0;) {
    incoming_.assign(in, in + n);
    faults_.disturb_serial(t, incoming_);
    bench_.autopilot().receive(incoming_.data(), incoming_.size(), next);
  }
  // The autopilot talks on whether or not anyone listens (SITL's bytes are drained either way).
  out_.clear();
  bench_.autopilot().transmit(next, bench_.vehicle().truth(), out_);
  faults_.disturb_serial(t, out_);
  if (!unplugged_ && !out_.empty() && ::write(pty_.master_fd, out_.data(), out_.size()) < 0 &&
      errno != EAGAIN) {
    spdlog::warn("pty write: {}", std::strerror(errno));
  }
}

void RealtimeBench::exchange_can(int64_t t, int64_t next) {
  const bool bus_up = !faults_.can_silent(t);
  can_out_.clear();
  bench_.gimbal_node().transmit(next, can_out_);
  can_frame noise[1];
  const int noise_count = faults_.can_garbage(t, noise, 1);
  for (int i = 0; i < noise_count; ++i) {
    can_->send(noise[i]);
  }
  for (const auto& f : can_out_) {
    if (bus_up) {
      can_->send(f);
    }
  }
  can_frame f;
  while (can_->receive(f, 0) > 0) {
    if (bus_up) {
      bench_.gimbal_node().receive(f, next);
    }
  }
}

void RealtimeBench::publish_truth(int64_t t, int64_t next) {
  const auto& truth = bench_.vehicle().truth();
  const auto& events = bench_.autopilot().events();
  truth_pub_.publish([&](BenchTruth& b) {
    b = BenchTruth{};
    b.t_ns = next;
    b.start_ns = start_;
    b.autopilot_mode = static_cast<uint8_t>(bench_.autopilot().mode());
    b.gps_ok = bench_.autopilot().gps_available();
    b.armed = bench_.autopilot().armed();
    b.landed = truth.landed;
    b.mission_complete = bench_.autopilot().mission_complete();
    b.in_failsafe = bench_.autopilot().in_failsafe();
    b.mode_commands = static_cast<uint32_t>(bench_.autopilot().mode_commands());
    b.collided = bench_.world().collides(truth.p_enu + Eigen::Vector3d(0, 0, 0.05));
    for (int i = 0; i < 3; ++i) {
      b.p_enu[i] = truth.p_enu[i];
      b.v_enu[i] = truth.v_enu[i];
    }
    b.rpy[0] = truth.roll;
    b.rpy[1] = truth.pitch;
    b.rpy[2] = truth.yaw;
    const Eigen::Quaterniond q(bench_.T_world_sensor().C());
    b.q_world_sensor[0] = q.w();
    b.q_world_sensor[1] = q.x();
    b.q_world_sensor[2] = q.y();
    b.q_world_sensor[3] = q.z();
    b.gimbal_joints[0] = bench_.gimbal().joints().roll;
    b.gimbal_joints[1] = bench_.gimbal().joints().pitch;
    b.gimbal_joints[2] = bench_.gimbal().joints().yaw;
    b.touchdown_speed_mps = truth.touchdown_speed_mps;
    b.frames_rendered = frames_rendered_.load(std::memory_order_relaxed);
    for (; events_seen_ < events.size() && b.event_count < 2; ++events_seen_) {
      const auto& e = events[events_seen_];
      std::snprintf(b.events[b.event_count], BenchTruth::kEventText, "%s", e.text.c_str());
      b.event_failsafe[b.event_count] = e.failsafe ? 1 : 0;
      ++b.event_count;
      spdlog::info("[{:7.2f} s] autopilot: {}", ns_to_seconds(t), e.text);
    }
  });
}

}  // namespace

int run_realtime_bench(const Scenario& sc, const RealtimeBenchOptions& opt,
                       const std::atomic<bool>& stop, RealtimeBenchStats& stats) {
  RealtimeBench(sc, opt, stats).run(stop);
  return 0;
}

}  // namespace homeward::hil
