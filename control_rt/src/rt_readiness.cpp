#include "homeward/control_rt/rt_readiness.hpp"

#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

namespace homeward::control {
namespace {

std::string read_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

int64_t limit(int resource) {
  rlimit r{};
  if (getrlimit(resource, &r) != 0) {
    return 0;
  }
  return r.rlim_cur == RLIM_INFINITY ? -1 : static_cast<int64_t>(r.rlim_cur);
}

std::string mib(int64_t bytes) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << static_cast<double>(bytes) / (1024.0 * 1024.0) << " MiB";
  return s.str();
}

using Verdict = RtCheck::Verdict;

RtCheck preemption(const RtFacts& f) {
  RtCheck c{"kernel preemption", f.kernel_release + " " + f.kernel_version, Verdict::kOk, ""};
  if (f.realtime_flag || f.kernel_version.find("PREEMPT_RT") != std::string::npos) {
    return c;
  }
  c.verdict = Verdict::kWarn;
  c.advice =
      "not a PREEMPT_RT kernel: wake-up latency is not bounded (Debian: "
      "linux-image-rt-arm64 / -rt-amd64; Jetson: the L4T real-time kernel)";
  return c;
}

RtCheck isolation(const RtFacts& f) {
  RtCheck c{"isolated CPU",
            "isolated [" + f.isolated_cpus + "] nohz_full [" + f.nohz_full_cpus + "]", Verdict::kOk,
            ""};
  const bool isolated = f.loop_cpu >= 0 && cpu_list_contains(f.isolated_cpus, f.loop_cpu);
  if (!isolated) {
    c.verdict = Verdict::kWarn;
    c.advice = f.loop_cpu < 0 ? "the loop is not pinned (rt.cpu: -1): pin it to an isolated core"
                              : "boot with isolcpus=" + std::to_string(f.loop_cpu) +
                                    " nohz_full=" + std::to_string(f.loop_cpu) +
                                    " rcu_nocbs=" + std::to_string(f.loop_cpu);
  }
  return c;
}

RtCheck rtprio(const RtFacts& f) {
  RtCheck c{"RLIMIT_RTPRIO",
            (f.rtprio_limit < 0 ? std::string("unlimited") : std::to_string(f.rtprio_limit)) +
                (f.privileged ? " (root: not binding)" : ""),
            Verdict::kOk, ""};
  if (!f.privileged && f.rtprio_limit >= 0 && f.rtprio_limit < f.loop_priority) {
    c.verdict = Verdict::kFail;
    c.advice = "SCHED_FIFO " + std::to_string(f.loop_priority) +
               " will be refused: LimitRTPRIO=" + std::to_string(f.loop_priority) +
               " in the unit (deploy/homeward-control.service) or rtprio in limits.conf";
  }
  return c;
}

RtCheck memlock(const RtFacts& f) {
  // mlockall(MCL_FUTURE) locks every mapping, RouDi's shared memory included, plus the
  // process's own (a margin of 64 MiB for code, heap and stacks).
  const int64_t need = f.roudi_pool_bytes + (int64_t{64} << 20);
  RtCheck c{"RLIMIT_MEMLOCK",
            (f.memlock_limit_bytes < 0 ? std::string("unlimited") : mib(f.memlock_limit_bytes)) +
                (f.privileged ? " (root: not binding)" : "") + ", RouDi's pools " +
                (f.roudi_pool_bytes > 0 ? mib(f.roudi_pool_bytes) : "unknown"),
            Verdict::kOk, ""};
  if (!f.privileged && f.memlock_limit_bytes >= 0 && f.memlock_limit_bytes < need) {
    c.verdict = Verdict::kFail;
    c.advice = "mlockall will fail: LimitMEMLOCK=infinity in the unit, or at least " + mib(need);
  }
  return c;
}

RtCheck dma_latency(const RtFacts& f) {
  RtCheck c{"/dev/cpu_dma_latency", f.dma_latency_writable ? "writable" : "not writable",
            Verdict::kOk, ""};
  if (!f.dma_latency_writable) {
    c.verdict = Verdict::kWarn;
    c.advice = "deep C-states stay allowed: run as root or grant write access (udev rule)";
  }
  return c;
}

RtCheck governor(const RtFacts& f) {
  RtCheck c{"CPU frequency governor", "", Verdict::kOk, ""};
  bool all_performance = true;
  for (const auto& g : f.governors) {
    c.value += (c.value.empty() ? "" : ",") + g;
    all_performance = all_performance && g == "performance";
  }
  if (f.governors.empty()) {
    c.value = "no cpufreq (fixed frequency or a virtual machine)";
  } else if (!all_performance) {
    c.verdict = Verdict::kWarn;
    c.advice = "frequency changes add latency: cpupower frequency-set -g performance";
  }
  return c;
}

}  // namespace

bool cpu_list_contains(const std::string& list, int cpu) {
  std::stringstream s(list);
  for (std::string item; std::getline(s, item, ',');) {
    const auto dash = item.find('-');
    try {
      const int lo = std::stoi(item.substr(0, dash));
      const int hi = dash == std::string::npos ? lo : std::stoi(item.substr(dash + 1));
      if (cpu >= lo && cpu <= hi) {
        return true;
      }
    } catch (const std::exception&) {
      return false;
    }
  }
  return false;
}

int64_t roudi_pool_bytes(const std::string& toml) {
  std::stringstream s(toml);
  int64_t total = 0, size = -1;
  for (std::string line; std::getline(s, line);) {
    const auto key_end = line.find('=');
    if (line.find("[[segment.mempool]]") != std::string::npos) {
      size = -1;
    } else if (key_end != std::string::npos) {
      std::string key = line.substr(0, key_end);
      key.erase(key.find_last_not_of(" \t") + 1);
      key.erase(0, key.find_first_not_of(" \t"));
      try {
        const int64_t value = std::stoll(line.substr(key_end + 1));
        if (key == "size") {
          size = value;
        } else if (key == "count" && size > 0) {
          total += size * value;
        }
      } catch (const std::exception&) {
        // A value that is not a number ("version = 1" parses; others are not pools).
      }
    }
  }
  return total;
}

RtFacts gather_rt_facts(int loop_priority, int loop_cpu, const std::string& roudi_config) {
  RtFacts f;
  utsname u{};
  if (uname(&u) == 0) {
    f.kernel_release = u.release;
    f.kernel_version = u.version;
  }
  f.realtime_flag = read_line("/sys/kernel/realtime") == "1";
  f.isolated_cpus = read_line("/sys/devices/system/cpu/isolated");
  f.nohz_full_cpus = read_line("/sys/devices/system/cpu/nohz_full");
  f.privileged = geteuid() == 0;
  f.rtprio_limit = limit(RLIMIT_RTPRIO);
  f.memlock_limit_bytes = limit(RLIMIT_MEMLOCK);
  f.dma_latency_writable = access("/dev/cpu_dma_latency", W_OK) == 0;
  const long cpus = sysconf(_SC_NPROCESSORS_CONF);
  for (long c = 0; c < cpus; ++c) {
    const std::string g =
        read_line("/sys/devices/system/cpu/cpu" + std::to_string(c) + "/cpufreq/scaling_governor");
    if (!g.empty()) {
      f.governors.push_back(g);
    }
  }
  std::ifstream toml(roudi_config);
  if (toml) {
    std::stringstream text;
    text << toml.rdbuf();
    f.roudi_pool_bytes = roudi_pool_bytes(text.str());
  }
  f.loop_priority = loop_priority;
  f.loop_cpu = loop_cpu;
  return f;
}

std::vector<RtCheck> judge_rt_readiness(const RtFacts& f) {
  return {preemption(f), isolation(f), rtprio(f), memlock(f), dma_latency(f), governor(f)};
}

}  // namespace homeward::control
