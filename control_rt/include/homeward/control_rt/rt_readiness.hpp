#pragma once
// Is this machine ready to fly the real-time loop? `homeward-control --check` gathers the facts
// a PREEMPT_RT deployment depends on (the kernel's preemption model, isolated and tickless
// CPUs, RLIMIT_RTPRIO and RLIMIT_MEMLOCK against the loop's priority and RouDi's shared-memory
// pools, /dev/cpu_dma_latency, the CPU frequency governors) and judges each with the fix that
// makes it pass. Gathering reads the system; judging is pure, so tests hand it facts.

#include <cstdint>
#include <string>
#include <vector>

namespace homeward::control {

struct RtFacts {
  std::string kernel_release;       // uname -r
  std::string kernel_version;       // uname -v: "... PREEMPT_RT ..." on a real-time kernel
  bool realtime_flag = false;       // /sys/kernel/realtime reads 1 (PREEMPT_RT kernels)
  std::string isolated_cpus;        // /sys/devices/system/cpu/isolated, "" when none
  std::string nohz_full_cpus;       // /sys/devices/system/cpu/nohz_full, "" when none
  bool privileged = false;          // root or CAP_SYS_NICE/CAP_IPC_LOCK: the limits do not bind
  int64_t rtprio_limit = 0;         // RLIMIT_RTPRIO (soft); -1: unlimited
  int64_t memlock_limit_bytes = 0;  // RLIMIT_MEMLOCK (soft); -1: unlimited
  bool dma_latency_writable = false;
  std::vector<std::string> governors;  // one per CPU that has cpufreq
  int64_t roudi_pool_bytes = 0;        // RouDi's pools from its config, 0: unknown
  int loop_priority = 80;
  int loop_cpu = -1;
};

struct RtCheck {
  enum class Verdict { kOk, kWarn, kFail };
  std::string name;
  std::string value;
  Verdict verdict = Verdict::kOk;
  std::string advice;  // what to change, when not ok
};

/// The facts of this machine, for a loop at the given priority and CPU, with RouDi's pools
/// read from roudi_config (a missing file leaves them unknown).
RtFacts gather_rt_facts(int loop_priority, int loop_cpu, const std::string& roudi_config);

/// One judgement per fact; kFail where the loop cannot get what it needs.
std::vector<RtCheck> judge_rt_readiness(const RtFacts& facts);

/// The bytes of every [[segment.mempool]] (size * count) in a RouDi TOML configuration.
int64_t roudi_pool_bytes(const std::string& toml_text);

/// Whether a CPU list such as "2-3,5" (the kernel's format) holds cpu.
bool cpu_list_contains(const std::string& list, int cpu);

}  // namespace homeward::control
