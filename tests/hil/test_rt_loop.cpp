// The control loop homeward-control runs (ControlLoopBody, the real drivers, iceoryx from a real
// RouDi) allocates nothing in steady state, through every state and fault path: one round of
// the scripted world (hil/loop_script.hpp) inside the counted cycles, counted by an interposed
// allocator.

#include <gtest/gtest.h>

#include <memory>

#include <fstream>

#include "../flightlog/foxglove_ulog.hpp"
#include "../ipc/roudi_fixture.hpp"
#include "homeward/control_rt/alloc_counter.hpp"
#include "homeward/hil/rt_loop_bench.hpp"

namespace homeward::hil {
namespace {

class RtLoop : public test::RoudiTest {};

TEST_F(RtLoop, TheCounterCountsThisThreadsAllocations) {
  if (!control::alloc_counter::active()) {
    GTEST_SKIP() << "a sanitizer build: the allocator is the sanitizer's, nothing is counted";
  }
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
  options.flight_log = ::testing::TempDir() + "homeward-test-rt-loop.ulg";  // logging included
  control::ControlConfig config;
  config.rt.allow_non_rt = true;  // without the privilege the loop would rightly refuse to fly
  const RtLoopBenchResult r = run_rt_loop_bench(options, config);
  EXPECT_EQ(r.cycles, 11500u);
  if (control::alloc_counter::active()) {
    EXPECT_EQ(r.allocations, 0u);
  }
  EXPECT_EQ(r.transitions_dropped, 0u);
  EXPECT_EQ(r.log_dropped, 0u);
  EXPECT_GT(r.log_written, r.cycles) << "a record every cycle, and the snapshots and transitions";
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

// The loop's flight log of that run, as an independent reader opens it: a record for every
// cycle, and every transition as a logged line.
TEST_F(RtLoop, ItsFlightLogOpensInAnIndependentReader) {
  const std::string path = ::testing::TempDir() + "homeward-test-rt-loop.ulg";
  test::ForeignUlog f;
  std::string why;
  if (!std::ifstream(path)) {
    GTEST_SKIP() << "the previous test wrote no log";
  }
  if (!test::read_with_foxglove(path, f, why)) {
    GTEST_SKIP() << "skipped: " << why;
  }
  ASSERT_EQ(f.dropouts, 0) << why;
  EXPECT_GE(f.counts["control_cycle"], 11500u);
  EXPECT_GT(f.counts["localization_snapshot"], 200u);
  EXPECT_GE(f.counts["state_transition"], 9u);
  EXPECT_EQ(f.logs.size(), f.counts["state_transition"]);
}

}  // namespace
}  // namespace homeward::hil
