// homeward-rtbench --rate HZ --duration S [--load] [--json] [--priority P] [--cpu N]
//
// Runs the control loop homeward-control runs (ControlLoopBody in the RtLoop, the real
// autopilot and gimbal drivers, its inputs through iceoryx from a RouDi it starts) against the
// scripted world of hil/loop_script.hpp, which drives every state and fault path inside the
// counted cycles, and reports for the loop thread in steady state: wake-up latency
// p50/p99/p99.9/max (time past the deadline, as cyclictest counts it), compute time p50/p99,
// deadline misses (late computes and periods skipped after a stall), heap allocations
// (interposed allocator), page faults (getrusage(RUSAGE_THREAD)), system calls by the kernel's
// syscall tracepoints (futex, and any other than clock_nanosleep), and the transitions made, by
// state entered and by cause. Then, in the same run, cyclictest at the same rate and priority,
// whose figures are printed beside. --load runs both under stress-ng on every core.

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <spdlog/spdlog.h>

#include "homeward/common/cli_checks.hpp"
#include "homeward/common/logging.hpp"
#include "homeward/hil/rt_loop_bench.hpp"
#include "homeward/ipc/roudi_process.hpp"
#include "homeward/ipc/runtime.hpp"

using namespace homeward;
using namespace homeward::hil;

namespace {

struct Wakeup {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
  uint64_t late = 0;  // wake-ups later than one period
  uint64_t samples = 0;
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

// "name": count, ... for one of the transition maps.
std::string json_counts(const std::map<std::string, uint64_t>& counts) {
  std::string out = "{";
  for (const auto& [name, n] : counts) {
    out += (out.size() > 1 ? ", \"" : "\"") + name + "\": " + std::to_string(n);
  }
  return out + "}";
}

std::string json_histogram(const LatencyHistogram& h) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "{\"p50\": %.1f, \"p99\": %.1f, \"max\": %.1f, \"count\": %llu}",
                h.percentile_us(0.5), h.percentile_us(0.99), h.max_us(),
                static_cast<unsigned long long>(h.count()));
  return buf;
}

Wakeup wakeup_of(const RtLoopBenchResult& r, double rate) {
  const auto& w = r.wakeup;
  return Wakeup{w.percentile_us(0.5), w.percentile_us(0.99),  w.percentile_us(0.999),
                w.max_us(),           w.above_us(1e6 / rate), w.count()};
}

void print_json(const RtLoopBenchResult& loop, const Wakeup& w, bool have_cyc, const Wakeup& cyc) {
  std::printf(
      "{\"loop\": {\"wakeup_us\": {\"p50\": %.1f, \"p99\": %.1f, \"p999\": %.1f, "
      "\"max\": %.1f}, \"compute_us\": {\"p50\": %.2f, \"p99\": %.2f, \"max\": %.2f}, \"cycles\": "
      "%llu, "
      "\"deadline_misses\": %llu, \"allocations\": %llu, \"page_faults\": %llu, "
      "\"futex_calls\": %s, \"wake_writes\": %s, \"other_syscalls\": %s, \"sched_fifo\": %s, "
      "\"late_wakeups\": %llu, \"script_rounds\": %llu, "
      "\"transitions_counted\": {\"states\": %s, \"causes\": %s}}, "
      "\"drivers\": {\"command_to_wire_us\": %s, \"autopilot_io\": {\"sched_fifo\": %s, "
      "\"wakeup_late_us\": %s}, \"gimbal_io\": {\"sched_fifo\": %s, \"wakeup_late_us\": %s}}, "
      "\"cyclictest\": ",
      w.p50, w.p99, w.p999, w.max, loop.compute.percentile_us(0.5),
      loop.compute.percentile_us(0.99), loop.compute.max_us(),
      static_cast<unsigned long long>(loop.cycles),
      static_cast<unsigned long long>(loop.deadline_misses),
      static_cast<unsigned long long>(loop.allocations),
      static_cast<unsigned long long>(loop.page_faults),
      loop.syscalls_counted ? std::to_string(loop.futex).c_str() : "null",
      loop.syscalls_counted ? std::to_string(loop.writes).c_str() : "null",
      loop.syscalls_counted ? std::to_string(loop.other_syscalls).c_str() : "null",
      loop.realtime ? "true" : "false", static_cast<unsigned long long>(w.late),
      static_cast<unsigned long long>(loop.script_rounds), json_counts(loop.states_entered).c_str(),
      json_counts(loop.causes).c_str(), json_histogram(loop.command_to_wire).c_str(),
      loop.autopilot_fifo ? "true" : "false", json_histogram(loop.autopilot_wakeup).c_str(),
      loop.gimbal_fifo ? "true" : "false", json_histogram(loop.gimbal_wakeup).c_str());
  if (have_cyc) {
    std::printf(
        "{\"wakeup_us\": {\"p50\": %.1f, \"p99\": %.1f, \"p999\": %.1f, \"max\": %.1f}, "
        "\"late_wakeups\": %llu}}\n",
        cyc.p50, cyc.p99, cyc.p999, cyc.max, static_cast<unsigned long long>(cyc.late));
  } else {
    std::printf("null}\n");
  }
}

void print_table(const RtLoopBenchResult& loop, const Wakeup& w, double rate, bool load,
                 bool have_cyc, const Wakeup& cyc, const std::string& cyc_error) {
  std::printf("homeward-rtbench: %.0f Hz, %llu cycles%s; SCHED_FIFO %s, memory %s\n", rate,
              static_cast<unsigned long long>(loop.cycles), load ? ", under stress-ng" : "",
              loop.realtime ? "yes" : "NO", loop.memory_locked ? "locked" : "NOT locked");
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
  row("wake-up p50 (us)", w.p50, cyc.p50);
  row("wake-up p99 (us)", w.p99, cyc.p99);
  row("wake-up p99.9 (us)", w.p999, cyc.p999);
  row("wake-up max (us)", w.max, cyc.max);
  row("wake-ups later than a period", static_cast<double>(w.late), static_cast<double>(cyc.late));
  std::printf("%-28s %12.2f\n", "compute p50 (us)", loop.compute.percentile_us(0.5));
  std::printf("%-28s %12.2f\n", "compute p99 (us)", loop.compute.percentile_us(0.99));
  std::printf("%-28s %12.2f\n", "compute max (us)", loop.compute.max_us());
  std::printf("%-28s %12llu   (%llu periods skipped after stalls)\n", "deadline misses",
              static_cast<unsigned long long>(loop.deadline_misses),
              static_cast<unsigned long long>(loop.skipped_periods));
  std::printf("%-28s %12llu\n", "heap allocations",
              static_cast<unsigned long long>(loop.allocations));
  std::printf("%-28s %12llu\n", "page faults", static_cast<unsigned long long>(loop.page_faults));
  if (loop.syscalls_counted) {
    std::printf("%-28s %12llu\n", "futex calls", static_cast<unsigned long long>(loop.futex));
    std::printf("%-28s %12llu   (eventfd: the autopilot I/O thread woken per setpoint)\n",
                "write calls", static_cast<unsigned long long>(loop.writes));
    std::printf("%-28s %12llu   (clock_nanosleep: %llu)\n", "other system calls",
                static_cast<unsigned long long>(loop.other_syscalls),
                static_cast<unsigned long long>(loop.sleeps));
  } else {
    std::printf("%-28s %12s   (%s)\n", "futex calls", "n/a", loop.syscalls_why.c_str());
  }
  auto io_row = [](const char* name, const LatencyHistogram& h) {
    std::printf("%-28s %8.1f %8.1f %8.1f   (%llu)\n", name, h.percentile_us(0.5),
                h.percentile_us(0.99), h.max_us(), static_cast<unsigned long long>(h.count()));
  };
  std::printf("%-28s %8s %8s %8s\n", "drivers (us)", "p50", "p99", "max");
  io_row("command to wire", loop.command_to_wire);
  io_row(loop.autopilot_fifo ? "autopilot I/O late wake-up" : "autopilot I/O (NO FIFO)",
         loop.autopilot_wakeup);
  io_row(loop.gimbal_fifo ? "gimbal I/O late wake-up" : "gimbal I/O (NO FIFO)", loop.gimbal_wakeup);
  std::printf("transitions in the counted cycles (%llu script rounds):\n",
              static_cast<unsigned long long>(loop.script_rounds));
  for (const auto& [state, n] : loop.states_entered) {
    std::printf("  entered %-14s %6llu\n", state.c_str(), static_cast<unsigned long long>(n));
  }
  for (const auto& [cause, n] : loop.causes) {
    std::printf("  cause %6llu  %s\n", static_cast<unsigned long long>(n), cause.c_str());
  }
  if (have_cyc) {
    std::printf("p99.9 ratio loop / cyclictest: %.2f\n", cyc.p999 > 0 ? w.p999 / cyc.p999 : 0.0);
  } else {
    std::printf("cyclictest: %s\n", cyc_error.c_str());
  }
}

ipc::RoudiProcess* g_roudi = nullptr;

void stop_roudi() {
  delete g_roudi;
  g_roudi = nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-rtbench: the control loop's real-time figures beside cyclictest's"};
  RtLoopBenchOptions options;
  bool load = false;
  bool json = false;
  bool no_cyclictest = false;
  std::string log_level = "warn";
  app.add_option("--rate", options.rate_hz, "loop rate, Hz")
      ->check(homeward::finite_range(1.0, 10000.0));
  app.add_option("--duration", options.duration_s, "seconds of steady state")
      ->check(homeward::finite_range(0.1, 3600.0));
  app.add_flag("--load", load, "run under stress-ng on every CPU");
  app.add_flag("--json", json, "print one JSON object");
  app.add_flag("--no-cyclictest", no_cyclictest, "skip the cyclictest baseline");
  app.add_option("--priority", options.priority, "SCHED_FIFO priority")->check(CLI::Range(2, 99));
  app.add_option("--cpu", options.cpu, "pin the loop (and cyclictest) to this CPU");
  app.add_option("--io-cpu", options.io_cpu,
                 "pin the drivers' I/O threads and the scripted world to this CPU");
  app.add_option("--log-level", log_level, "info shows the script's steps")
      ->check(CLI::IsMember(homeward::log_level_names()));
  CLI11_PARSE(app, argc, argv);
  homeward::init_logging("homeward-rtbench", log_level);
  options.log_script = log_level == "info" || log_level == "debug" || log_level == "trace";

  ipc::RoudiOptions roudi_options;
  roudi_options.log_file = "/tmp/homeward-rtbench-roudi.log";
  try {
    g_roudi = new ipc::RoudiProcess(roudi_options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-rtbench: cannot start RouDi: %s\n", e.what());
    return 1;
  }
  // Stopped after the runtime's static destructor has unregistered this process: a RouDi that
  // stops while its clients are registered sends them SIGTERM.
  std::atexit(stop_roudi);
  ipc::init_runtime("homeward-rtbench");

  const pid_t stress = load ? start_stress() : -1;
  if (load) {
    sleep(1);
  }
  if (!json) {
    std::fprintf(stderr, "homeward-rtbench: control loop at %.0f Hz for %.0f s%s...\n",
                 options.rate_hz, options.duration_s, load ? " under stress-ng" : "");
  }
  // The bench measures the loop with or without the privilege (the table says which), so the
  // loop flies either way.
  homeward::control::ControlConfig config;
  config.rt.allow_non_rt = true;
  RtLoopBenchResult loop;
  try {
    loop = run_rt_loop_bench(options, config);
  } catch (const std::exception& e) {
    stop_stress(stress);
    std::fprintf(stderr, "homeward-rtbench: %s\n", e.what());
    return 1;
  }
  Wakeup cyc;
  std::string cyc_error = "skipped";
  bool have_cyc = false;
  if (!no_cyclictest) {
    if (!json) {
      std::fprintf(stderr, "homeward-rtbench: cyclictest at the same rate and priority...\n");
    }
    have_cyc = run_cyclictest(options.rate_hz, options.duration_s, options.priority, options.cpu,
                              cyc, cyc_error);
  }
  stop_stress(stress);
  const Wakeup w = wakeup_of(loop, options.rate_hz);
  if (json) {
    print_json(loop, w, have_cyc, cyc);
  } else {
    print_table(loop, w, options.rate_hz, load, have_cyc, cyc, cyc_error);
  }
  return 0;
}
