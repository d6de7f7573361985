// homeward-control --check's judgements on facts handed in: a deployment-ready machine passes,
// limits that would make SCHED_FIFO or mlockall fail are failures naming the fix, and RouDi's
// pools are summed from its real configuration file.

#include <gtest/gtest.h>

#include "../tool_run.hpp"

#include <fstream>
#include <sstream>

#include "homeward/control_rt/rt_readiness.hpp"

namespace homeward::control {
namespace {

using Verdict = RtCheck::Verdict;

RtFacts ready_machine() {
  RtFacts f;
  f.kernel_release = "6.1.0-18-rt-arm64";
  f.kernel_version = "#1 SMP PREEMPT_RT Debian 6.1.76-1";
  f.realtime_flag = true;
  f.isolated_cpus = std::string(1, '3');  // not = "3": GCC 12 warns falsely (-Wrestrict)
  f.nohz_full_cpus = f.isolated_cpus;
  f.rtprio_limit = 95;
  f.memlock_limit_bytes = -1;
  f.dma_latency_writable = true;
  f.governors = {"performance", "performance", "performance", "performance"};
  f.roudi_pool_bytes = 100 << 20;
  f.loop_priority = 80;
  f.loop_cpu = 3;
  return f;
}

const RtCheck& find(const std::vector<RtCheck>& checks, const std::string& name) {
  for (const auto& c : checks) {
    if (c.name == name) {
      return c;
    }
  }
  throw std::runtime_error("no check " + name);
}

TEST(RtReadiness, APreemptRtKernelWithAnIsolatedCoreAndTheLimitsPassesEverything) {
  for (const auto& c : judge_rt_readiness(ready_machine())) {
    EXPECT_EQ(c.verdict, Verdict::kOk) << c.name << ": " << c.value << " " << c.advice;
  }
}

TEST(RtReadiness, LimitsThatRefuseSchedFifoOrMlockallFailAndNameTheUnitSetting) {
  RtFacts f = ready_machine();
  f.rtprio_limit = 0;                 // a user's default
  f.memlock_limit_bytes = 8ll << 20;  // 8 MiB, Debian's default
  const auto checks = judge_rt_readiness(f);
  const RtCheck& rtprio = find(checks, "RLIMIT_RTPRIO");
  EXPECT_EQ(rtprio.verdict, Verdict::kFail);
  EXPECT_NE(rtprio.advice.find("LimitRTPRIO=80"), std::string::npos) << rtprio.advice;
  const RtCheck& memlock = find(checks, "RLIMIT_MEMLOCK");
  EXPECT_EQ(memlock.verdict, Verdict::kFail);
  EXPECT_NE(memlock.advice.find("LimitMEMLOCK"), std::string::npos) << memlock.advice;
  f.privileged = true;  // root: the limits do not bind
  for (const auto& c : judge_rt_readiness(f)) {
    EXPECT_NE(c.verdict, Verdict::kFail) << c.name;
  }
}

TEST(RtReadiness, AGeneralPurposeKernelUnpinnedAndOnDemandOnlyWarns) {
  RtFacts f = ready_machine();
  f.realtime_flag = false;
  f.kernel_version = "#1 SMP PREEMPT_DYNAMIC Debian 6.1.76-1";
  f.isolated_cpus = "";
  f.governors = {"ondemand", "performance"};
  const auto checks = judge_rt_readiness(f);
  EXPECT_EQ(find(checks, "kernel preemption").verdict, Verdict::kWarn);
  EXPECT_EQ(find(checks, "isolated CPU").verdict, Verdict::kWarn);
  EXPECT_NE(find(checks, "isolated CPU").advice.find("isolcpus=3"), std::string::npos);
  EXPECT_EQ(find(checks, "CPU frequency governor").verdict, Verdict::kWarn);
}

TEST(RtReadiness, CpuListsAreReadAsTheKernelWritesThem) {
  EXPECT_TRUE(cpu_list_contains("2-3,5", 3));
  EXPECT_TRUE(cpu_list_contains("2-3,5", 5));
  EXPECT_FALSE(cpu_list_contains("2-3,5", 4));
  EXPECT_FALSE(cpu_list_contains("", 0));
}

TEST(RtReadiness, RouDisPoolsAreSummedFromTheShippedConfiguration) {
  std::ifstream in(std::string(HOMEWARD_CONFIG_DIR) + "/roudi.toml");
  ASSERT_TRUE(in);
  std::stringstream text;
  text << in.rdbuf();
  // 128 x 10000 + 1 KiB x 5000 + 16 KiB x 1000 + 128 KiB x 64 + 1 MiB x 8 + 2 MiB x 32.
  EXPECT_EQ(roudi_pool_bytes(text.str()), 106670080);
}

}  // namespace
// The control unit runs --check before the loop: a configuration it cannot read is a line that
// names the file and exit 1 (it used to abort, rc 134).
TEST(RtCheck, AMissingConfigurationIsNamedNotAnAbort) {
  const std::string missing = ::testing::TempDir() + "homeward-no-such-control.yaml";
  const test::ToolRun r =
      test::run_tool(std::string(HOMEWARD_CONTROL_BIN) + " --check --config " + missing);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
}

}  // namespace homeward::control
