#include "homeward/hil/rt_loop_bench.hpp"

#include <sys/resource.h>

#include <memory>
#include <thread>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/alloc_counter.hpp"
#include "homeward/control_rt/control_log.hpp"
#include "homeward/control_rt/control_loop_body.hpp"
#include "homeward/control_rt/rt_loop.hpp"
#include "homeward/control_rt/syscall_counter.hpp"
#include "homeward/drivers/autopilot/autopilot_driver.hpp"
#include "homeward/drivers/gimbal/gimbal_driver.hpp"
#include "homeward/flightlog/flight_recorder.hpp"
#include "homeward/hil/loop_script.hpp"

namespace homeward::hil {
namespace {

uint64_t thread_faults() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return static_cast<uint64_t>(u.ru_minflt + u.ru_majflt);
}

// The process's body, wrapped: the counters open and close on the loop thread around the
// steady-state cycles; each cycle is the real body's, untouched.
class MeasuredBody final : public control::LoopBody {
 public:
  MeasuredBody(control::ControlLoopBody& body, RtLoopBenchResult& result)
      : body_(body), result_(result) {}

  void cycle(int64_t now_ns, int64_t deadline_ns) override { body_.cycle(now_ns, deadline_ns); }

  void steady_state_begin() override {
    syscalls_ = std::make_unique<control::SyscallCounter>();  // this thread's, opened by it
    if (syscalls_->available()) {
      syscalls_->reset();
    }
    faults_before_ = thread_faults();
    steady_ns_.store(monotonic_now_ns());
    control::alloc_counter::begin();
    if (syscalls_->available()) {
      syscalls_->enable();
    }
  }

  void steady_state_end() override {
    if (syscalls_->available()) {
      syscalls_->disable();  // this ioctl's own entry is counted: subtracted below
    }
    result_.allocations = control::alloc_counter::end();
    result_.page_faults = thread_faults() - faults_before_;
    end_ns_.store(monotonic_now_ns());
  }

  /// When the counted cycles began and ended (0 until then): the window transitions count in.
  int64_t steady_ns() const { return steady_ns_.load(); }
  int64_t end_ns() const { return end_ns_.load(); }
  control::SyscallCounter* syscalls() { return syscalls_.get(); }

 private:
  control::ControlLoopBody& body_;
  RtLoopBenchResult& result_;
  std::unique_ptr<control::SyscallCounter> syscalls_;
  uint64_t faults_before_ = 0;
  std::atomic<int64_t> steady_ns_{0};
  std::atomic<int64_t> end_ns_{0};
};

void count_transition(const control::Transition& t, const MeasuredBody& measured,
                      RtLoopBenchResult& r) {
  const int64_t begin = measured.steady_ns();
  const int64_t end = measured.end_ns();
  if (begin == 0 || t.t_ns < begin || (end != 0 && t.t_ns > end)) {
    return;  // in the warm-up, or after the last counted cycle
  }
  ++r.states_entered[control::to_string(t.to)];
  ++r.causes[control::to_string(t.cause)];
}

void take_loop_figures(const control::RtLoop& loop, MeasuredBody& measured, RtLoopBenchResult& r) {
  const auto& s = loop.stats();
  r.wakeup = s.wakeup;
  r.compute = s.compute;
  r.cycles = s.cycles;
  r.deadline_misses = s.deadline_misses;
  r.skipped_periods = s.skipped_periods;
  r.realtime = s.realtime;
  r.memory_locked = s.memory_locked;
  r.warning = loop.warning();
  control::SyscallCounter* syscalls = measured.syscalls();
  if (syscalls != nullptr && syscalls->available()) {
    r.syscalls_counted = true;
    r.futex = syscalls->futex();
    r.sleeps = syscalls->clock_nanosleep();
    r.writes = syscalls->write();
    const uint64_t total = syscalls->total();
    const uint64_t known = r.sleeps + r.writes + 1;
    r.other_syscalls = total > known ? total - known : 0;
  } else if (syscalls != nullptr) {
    r.syscalls_why = syscalls->why();
  }
}

}  // namespace

RtLoopBenchResult run_rt_loop_bench(const RtLoopBenchOptions& options,
                                    const control::ControlConfig& base) {
  LoopScriptOptions script_options;
  script_options.can_path = options.can_path;
  script_options.log_steps = options.log_script;
  script_options.cpu = options.io_cpu;
  LoopScript script(script_options);

  control::ControlConfig config = base;
  config.rt.rate_hz = options.rate_hz;
  config.autopilot.device = script.autopilot_device();
  config.gimbal.bus = script.gimbal_bus();
  config.autopilot.io_cpu = options.io_cpu;
  config.gimbal.io_cpu = options.io_cpu;
  drivers::AutopilotDriver autopilot(config.autopilot);
  drivers::GimbalDriver gimbal(config.gimbal);
  autopilot.start();
  gimbal.start();

  RtLoopBenchResult r;
  control::ControlLoopBody body(config, autopilot, &gimbal);
  const auto recorder = flightlog::FlightRecorder::start_in(options.flight_log, "homeward-rtbench",
                                                            control::ControlLog::topics());
  std::unique_ptr<control::ControlLog> log;
  if (recorder) {
    log = std::make_unique<control::ControlLog>(*recorder);
    body.set_log(log.get());
  }
  MeasuredBody measured(body, r);
  control::RtLoopOptions loop_options;
  loop_options.rate_hz = options.rate_hz;
  loop_options.priority = options.priority;
  loop_options.cpu = options.cpu;
  loop_options.lock_memory = options.lock_memory;
  loop_options.warmup_cycles =
      static_cast<uint64_t>(std::max(1.0, options.rate_hz * options.warmup_s));
  loop_options.max_cycles = static_cast<uint64_t>(options.rate_hz * options.duration_s);
  control::RtLoop loop(loop_options, measured);
  body.attach(loop);
  // The script's round begins as the counted cycles do, so that every path falls inside them.
  loop.start();
  while (measured.steady_ns() == 0 && loop.running()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  script.start();
  control::Transition t;
  while (measured.end_ns() == 0 && loop.running()) {
    while (body.take_transition(t)) {
      count_transition(t, measured, r);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  loop.join();
  while (body.take_transition(t)) {
    count_transition(t, measured, r);
  }
  script.stop();
  gimbal.stop();
  autopilot.stop();
  if (recorder) {
    recorder->stop();
    r.log_written = recorder->written();
    r.log_dropped = recorder->dropped();
  }
  r.command_to_wire = autopilot.io_timing().command_to_wire;
  r.autopilot_wakeup = autopilot.io_timing().wakeup;
  r.autopilot_fifo = autopilot.io_realtime() > 0;
  r.gimbal_wakeup = gimbal.io_wakeup();
  r.gimbal_fifo = gimbal.io_realtime() > 0;
  take_loop_figures(loop, measured, r);
  r.script_realtime = script.realtime();
  r.script_rounds = script.rounds();
  r.transitions_dropped = body.transitions_dropped();
  return r;
}

}  // namespace homeward::hil
