// The RT loop thread allocates nothing in steady state: 10,000 cycles of the real loop (RtLoop
// around ControlCore, fed through the wait-free channels) counted by an interposed allocator.

#include <gtest/gtest.h>

#include <memory>

#include "homeward/control_rt/alloc_counter.hpp"
#include "rt_harness.hpp"

namespace homeward::control {
namespace {

TEST(RtAllocations, TheCounterCountsThisThreadsAllocations) {
  alloc_counter::begin();
  auto p = std::make_unique<int>(3);
  void* q = std::malloc(16);
  // Keep the compiler from eliding the pair (it may, for new and malloc alike).
  asm volatile("" : : "g"(p.get()), "g"(q) : "memory");
  const uint64_t n = alloc_counter::end();
  std::free(q);
  EXPECT_EQ(n, 2u) << "the interposed allocator must be linked, or the next test proves nothing";
}

TEST(RtAllocations, ZeroInTenThousandCyclesOfTheControlLoop) {
  ControlConfig config;
  SimulatedInputs inputs;
  inputs.start();
  auto body = std::make_unique<SimulatedLoopBody>(config, inputs);
  RtLoopOptions options;
  options.rate_hz = 2000.0;
  options.warmup_cycles = 500;
  options.max_cycles = 10000;
  options.lock_memory = false;  // the test may run without the privilege; the count is the point
  uint64_t allocations = 0;
  RtLoop loop(options, [&body](int64_t now, int64_t) { (*body)(now); });
  loop.on_steady_state_begin = [] { alloc_counter::begin(); };
  loop.on_steady_state_end = [&allocations] { allocations = alloc_counter::end(); };
  loop.start();
  loop.join();
  inputs.stop();
  EXPECT_EQ(loop.stats().cycles, 10000u);
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(body->state(), State::kReturn) << "the loop really flew the return";
}

}  // namespace
}  // namespace homeward::control
