// The control loop homeward-control runs (ControlLoopBody, the real drivers, iceoryx from a real
// RouDi) allocates nothing in steady state, through every state and fault path: one round of
// the scripted world (hil/loop_script.hpp) inside the counted cycles, counted by an interposed
// allocator.

#include <gtest/gtest.h>

#include <memory>

#include "../ipc/roudi_fixture.hpp"
#include "homeward/control_rt/alloc_counter.hpp"
#include "homeward/hil/rt_loop_bench.hpp"

namespace homeward::hil {
namespace {

class RtLoop : public test::RoudiTest {};

TEST_F(RtLoop, TheCounterCountsThisThreadsAllocations) {
  control::alloc_counter::begin();
  auto p = std::make_unique<int>(3);
  void* q = std::malloc(16);
  // Keep the compiler from eliding the pair (it may, for new and malloc alike).
  asm volatile("" : : "g"(p.get()), "g"(q) : "memory");
  const uint64_t n = control::alloc_counter::end();
  std::free(q);
  EXPECT_EQ(n, 2u) << "the interposed allocator must be linked, or the next test proves nothing";
}

TEST_F(RtLoop, NoAllocationThroughEveryStateAndFaultPathOfTheRealBody) {
  RtLoopBenchOptions options;
  options.rate_hz = 500.0;
  options.duration_s = 23.0;    // one round of the script, and a little
  options.lock_memory = false;  // the test may run without the privilege; the count is the point
  options.log_script = true;
  options.can_path = ::testing::TempDir() + "homeward-test-rt-loop-can.sock";
  control::ControlConfig config;
  config.rt.allow_non_rt = true;  // without the privilege the loop would rightly refuse to fly
  const RtLoopBenchResult r = run_rt_loop_bench(options, config);
  EXPECT_EQ(r.cycles, 11500u);
  EXPECT_EQ(r.allocations, 0u);
  EXPECT_EQ(r.transitions_dropped, 0u);
  using control::Cause;
  using control::State;
  for (State s : {State::kLearn, State::kReturn, State::kHold, State::kHomeHover, State::kManual}) {
    EXPECT_EQ(r.states_entered.count(control::to_string(s)), 1u)
        << control::to_string(s) << " was never entered in the counted cycles";
  }
  for (Cause c : {Cause::kOperatorLearn, Cause::kGpsLost, Cause::kSnapshotStale,
                  Cause::kSnapshotInvalid, Cause::kSnapshotJump, Cause::kLocalizationWeak,
                  Cause::kLocalizationRecovered, Cause::kArrivedHome, Cause::kPilotTakeover}) {
    EXPECT_EQ(r.causes.count(control::to_string(c)), 1u)
        << "no transition for \"" << control::to_string(c) << "\" in the counted cycles";
  }
}

}  // namespace
}  // namespace homeward::hil
