// homeward-rtbench --rate HZ --duration S [--load] [--json] [--priority P] [--cpu N]
//
// Runs the real control loop (RtLoop around ControlCore, fed by simulated perception, autopilot
// and gimbal through the same wait-free channels as the process) and reports, for the loop
// thread in steady state: wake-up latency p50/p99/p99.9/max (time past the deadline, as
// cyclictest counts it), compute time p50/p99, deadline misses (late computes and periods
// skipped after a stall), heap allocations (interposed allocator), page faults
// (getrusage(RUSAGE_THREAD)), and system calls by the kernel's syscall tracepoints: futex, and
// any other than clock_nanosleep. Then, in the same run, cyclictest at the same rate and
// priority, whose figures are printed beside. --load runs both under stress-ng on every core.

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "../../tests/control/rt_harness.hpp"
#include "homeward/control_rt/alloc_counter.hpp"
#include "homeward/control_rt/syscall_counter.hpp"

using namespace homeward;
using namespace homeward::control;

namespace {

struct Wakeup {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
  uint64_t late = 0;  // wake-ups later than one period
  uint64_t samples = 0;
};

struct LoopResult {
  Wakeup wakeup;
  double compute_p50 = 0, compute_p99 = 0;
  uint64_t cycles = 0, deadline_misses = 0, skipped = 0, allocations = 0, page_faults = 0;
  bool syscalls_counted = false;
  std::string syscalls_why;
  uint64_t futex = 0, other_syscalls = 0, sleeps = 0;
  bool realtime = false, locked = false;
  std::string warning;
};

pid_t start_stress() {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    execlp("stress-ng", "stress-ng", "--cpu", "0", "--quiet", static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

void stop_stress(pid_t pid) {
  if (pid > 0) {
    kill(-pid, SIGTERM);
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
  }
}

uint64_t thread_faults() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return static_cast<uint64_t>(u.ru_minflt + u.ru_majflt);
}

LoopResult run_loop(double rate, double duration, int priority, int cpu) {
  ControlConfig config;
  config.rt.rate_hz = rate;
  SimulatedInputs inputs;
  inputs.start();
  auto body = std::make_unique<SimulatedLoopBody>(config, inputs);
  RtLoopOptions options;
  options.rate_hz = rate;
  options.priority = priority;
  options.cpu = cpu;
  options.lock_memory = true;
  options.warmup_cycles = static_cast<uint64_t>(std::max(100.0, rate * 0.5));
  options.max_cycles = static_cast<uint64_t>(rate * duration);
  LoopResult r;
  std::unique_ptr<SyscallCounter> syscalls;
  uint64_t faults_before = 0;
  RtLoop loop(options, [&body](int64_t now, int64_t) { (*body)(now); });
  loop.on_steady_state_begin = [&] {
    syscalls = std::make_unique<SyscallCounter>();  // opened by the loop thread, for itself
    if (syscalls->available()) {
      syscalls->reset();
    }
    faults_before = thread_faults();
    alloc_counter::begin();
    if (syscalls->available()) {
      syscalls->enable();
    }
  };
  loop.on_steady_state_end = [&] {
    if (syscalls->available()) {
      syscalls->disable();  // this ioctl's own entry is counted: subtracted below
    }
    r.allocations = alloc_counter::end();
    r.page_faults = thread_faults() - faults_before;
  };
  loop.start();
  loop.join();
  inputs.stop();
  const auto& s = loop.stats();
  const double period_us = 1e6 / rate;
  r.wakeup = Wakeup{s.wakeup.percentile_us(0.5),   s.wakeup.percentile_us(0.99),
                    s.wakeup.percentile_us(0.999), s.wakeup.max_us(),
                    s.wakeup.above_us(period_us),  s.wakeup.count()};
  r.compute_p50 = s.compute.percentile_us(0.5);
  r.compute_p99 = s.compute.percentile_us(0.99);
  r.cycles = s.cycles;
  r.deadline_misses = s.deadline_misses;
  r.skipped = s.skipped_periods;
  r.realtime = s.realtime;
  r.locked = s.memory_locked;
  r.warning = loop.warning();
  if (syscalls && syscalls->available()) {
    r.syscalls_counted = true;
    r.futex = syscalls->futex();
    r.sleeps = syscalls->clock_nanosleep();
    const uint64_t total = syscalls->total();
    r.other_syscalls = total > r.sleeps + 1 ? total - r.sleeps - 1 : 0;
  } else if (syscalls) {
    r.syscalls_why = syscalls->why();
  }
  return r;
}

bool run_cyclictest(double rate, double duration, int priority, int cpu, Wakeup& out,
                    std::string& error) {
  const int interval_us = static_cast<int>(std::lround(1e6 / rate));
  const long loops = static_cast<long>(rate * duration);
  std::string cmd = "cyclictest -q -m -p " + std::to_string(priority) + " -i " +
                    std::to_string(interval_us) + " -l " + std::to_string(loops) + " -h 20000";
  if (cpu >= 0) {
    cmd += " -a " + std::to_string(cpu);
  }
  cmd += " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) {
    error = "cannot run cyclictest";
    return false;
  }
  std::vector<uint64_t> buckets(20000, 0);
  uint64_t overflows = 0;
  double max = 0;
  char line[4096];
  bool any = false;
  while (fgets(line, sizeof(line), p) != nullptr) {
    unsigned long bucket = 0, count = 0;
    if (line[0] != '#' && std::sscanf(line, "%lu %lu", &bucket, &count) == 2 &&
        bucket < buckets.size()) {
      buckets[bucket] = count;
      any = true;
    } else if (std::strncmp(line, "# Histogram Overflows:", 22) == 0) {
      overflows = std::strtoull(line + 22, nullptr, 10);
    } else if (std::strncmp(line, "# Max Latencies:", 16) == 0) {
      max = std::strtod(line + 16, nullptr);
    }
  }
  const int status = pclose(p);
  if (!any || status != 0) {
    error = "cyclictest failed (is rt-tests installed, and are we root?)";
    return false;
  }
  uint64_t total = overflows;
  for (auto c : buckets) {
    total += c;
  }
  auto quantile = [&](double q) {
    const auto rank = static_cast<uint64_t>(q * static_cast<double>(total - 1)) + 1;
    uint64_t seen = 0;
    for (std::size_t i = 0; i < buckets.size(); ++i) {
      seen += buckets[i];
      if (seen >= rank) {
        return static_cast<double>(i) + 0.5;
      }
    }
    return max;
  };
  out.samples = total;
  out.p50 = quantile(0.5);
  out.p99 = quantile(0.99);
  out.p999 = quantile(0.999);
  out.max = max;
  out.late = overflows;
  for (std::size_t i = static_cast<std::size_t>(interval_us); i < buckets.size(); ++i) {
    out.late += buckets[i];
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-rtbench: the control loop's real-time figures beside cyclictest's"};
  double rate = 1000.0;
  double duration = 100.0;
  bool load = false;
  bool json = false;
  bool no_cyclictest = false;
  int priority = 80;
  int cpu = -1;
  app.add_option("--rate", rate, "loop rate, Hz")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--duration", duration, "seconds of steady state per measurement")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_flag("--load", load, "run under stress-ng on every CPU");
  app.add_flag("--json", json, "print one JSON object");
  app.add_flag("--no-cyclictest", no_cyclictest, "skip the cyclictest baseline");
  app.add_option("--priority", priority, "SCHED_FIFO priority")->check(CLI::Range(1, 99));
  app.add_option("--cpu", cpu, "pin the loop (and cyclictest) to this CPU");
  CLI11_PARSE(app, argc, argv);

  const pid_t stress = load ? start_stress() : -1;
  if (load) {
    sleep(1);
  }
  if (!json) {
    std::fprintf(stderr, "homeward-rtbench: control loop at %.0f Hz for %.0f s%s...\n", rate,
                 duration, load ? " under stress-ng" : "");
  }
  const LoopResult loop = run_loop(rate, duration, priority, cpu);
  Wakeup cyc;
  std::string cyc_error = "skipped";
  bool have_cyc = false;
  if (!no_cyclictest) {
    if (!json) {
      std::fprintf(stderr, "homeward-rtbench: cyclictest at the same rate and priority...\n");
    }
    have_cyc = run_cyclictest(rate, duration, priority, cpu, cyc, cyc_error);
  }
  stop_stress(stress);

  if (json) {
    std::printf(
        "{\"loop\": {\"wakeup_us\": {\"p50\": %.1f, \"p99\": %.1f, \"p999\": %.1f, "
        "\"max\": %.1f}, \"compute_us\": {\"p50\": %.2f, \"p99\": %.2f}, \"cycles\": %llu, "
        "\"deadline_misses\": %llu, \"allocations\": %llu, \"page_faults\": %llu, "
        "\"futex_calls\": %s, \"other_syscalls\": %s, \"sched_fifo\": %s, "
        "\"late_wakeups\": %llu}, \"cyclictest\": ",
        loop.wakeup.p50, loop.wakeup.p99, loop.wakeup.p999, loop.wakeup.max, loop.compute_p50,
        loop.compute_p99, static_cast<unsigned long long>(loop.cycles),
        static_cast<unsigned long long>(loop.deadline_misses),
        static_cast<unsigned long long>(loop.allocations),
        static_cast<unsigned long long>(loop.page_faults),
        loop.syscalls_counted ? std::to_string(loop.futex).c_str() : "null",
        loop.syscalls_counted ? std::to_string(loop.other_syscalls).c_str() : "null",
        loop.realtime ? "true" : "false", static_cast<unsigned long long>(loop.wakeup.late));
    if (have_cyc) {
      std::printf(
          "{\"wakeup_us\": {\"p50\": %.1f, \"p99\": %.1f, \"p999\": %.1f, \"max\": %.1f}, "
          "\"late_wakeups\": %llu}}\n",
          cyc.p50, cyc.p99, cyc.p999, cyc.max, static_cast<unsigned long long>(cyc.late));
    } else {
      std::printf("null}\n");
    }
    return 0;
  }
  std::printf("homeward-rtbench: %.0f Hz, %llu cycles%s; SCHED_FIFO %s, memory %s\n", rate,
              static_cast<unsigned long long>(loop.cycles), load ? ", under stress-ng" : "",
              loop.realtime ? "yes" : "NO", loop.locked ? "locked" : "NOT locked");
  if (!loop.warning.empty()) {
    std::printf("warning: %s\n", loop.warning.c_str());
  }
  std::printf("%-28s %12s %12s\n", "", "control loop", "cyclictest");
  auto row = [&](const char* name, double a, double b) {
    if (have_cyc) {
      std::printf("%-28s %12.1f %12.1f\n", name, a, b);
    } else {
      std::printf("%-28s %12.1f %12s\n", name, a, "-");
    }
  };
  row("wake-up p50 (us)", loop.wakeup.p50, cyc.p50);
  row("wake-up p99 (us)", loop.wakeup.p99, cyc.p99);
  row("wake-up p99.9 (us)", loop.wakeup.p999, cyc.p999);
  row("wake-up max (us)", loop.wakeup.max, cyc.max);
  row("wake-ups later than a period", static_cast<double>(loop.wakeup.late),
      static_cast<double>(cyc.late));
  std::printf("%-28s %12.2f\n", "compute p50 (us)", loop.compute_p50);
  std::printf("%-28s %12.2f\n", "compute p99 (us)", loop.compute_p99);
  std::printf("%-28s %12llu   (%llu periods skipped after stalls)\n", "deadline misses",
              static_cast<unsigned long long>(loop.deadline_misses),
              static_cast<unsigned long long>(loop.skipped));
  std::printf("%-28s %12llu\n", "heap allocations",
              static_cast<unsigned long long>(loop.allocations));
  std::printf("%-28s %12llu\n", "page faults", static_cast<unsigned long long>(loop.page_faults));
  if (loop.syscalls_counted) {
    std::printf("%-28s %12llu\n", "futex calls", static_cast<unsigned long long>(loop.futex));
    std::printf("%-28s %12llu   (clock_nanosleep: %llu)\n", "other system calls",
                static_cast<unsigned long long>(loop.other_syscalls),
                static_cast<unsigned long long>(loop.sleeps));
  } else {
    std::printf("%-28s %12s   (%s)\n", "futex calls", "n/a", loop.syscalls_why.c_str());
  }
  if (have_cyc) {
    std::printf("p99.9 ratio loop / cyclictest: %.2f\n",
                cyc.p999 > 0 ? loop.wakeup.p999 / cyc.p999 : 0.0);
  } else {
    std::printf("cyclictest: %s\n", cyc_error.c_str());
  }
  return 0;
}
