// The safety case, fault by fault: each kind of the matrix injected into the short lockstep
// mission (config/scenarios/faults-base.yaml). What a user would see go wrong: a fault that is
// noticed late or not at all, a wrong reaction (a HOLD that never recovers, no failsafe when
// control dies), a vehicle that does not get home when it should, a damaged map.

#include <gtest/gtest.h>

#include <filesystem>
#include <ostream>

#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/fault_matrix.hpp"

#ifndef HOMEWARD_SOURCE_DIR
#error "HOMEWARD_SOURCE_DIR must be defined"
#endif

namespace homeward::hil {

// How GoogleTest names an entry in its output (instead of dumping its bytes).
void PrintTo(const MatrixEntry& e, std::ostream* os) {
  *os << e.fault.type << " (expect " << e.fault.expect << ")";
}

namespace {

class FaultMatrix : public ::testing::TestWithParam<MatrixEntry> {};

TEST_P(FaultMatrix, IsDetectedInTimeAndHandledAsExpected) {
  const MatrixEntry& e = GetParam();
  if (e.realtime_only) {
    GTEST_SKIP() << e.fault.type << " needs the real-time bench (homeward-mission --realtime)";
  }
  const Scenario base =
      load_scenario(std::string(HOMEWARD_SOURCE_DIR) + "/config/scenarios/faults-base.yaml");
  MissionOptions options;
  options.out_dir = (std::filesystem::temp_directory_path() / "homeward-fault-matrix").string();
  options.progress = false;
  const MatrixResult r = run_fault_entry(base, e, options, false);
  const FaultRecord& f = r.record;
  EXPECT_TRUE(f.map_intact || e.fault.type == "map_corrupt") << "the map was damaged";
  EXPECT_TRUE(r.detected_in_time) << "detected after " << f.detected_after_ms << " ms, limit "
                                  << e.detect_within_ms << " ms";
  EXPECT_TRUE(f.pass) << "expected " << f.expected << ", observed " << f.observed << " ("
                      << f.action << " after " << f.acted_after_ms << " ms), result " << f.result;
}

std::string name(const ::testing::TestParamInfo<MatrixEntry>& info) {
  return info.param.fault.type;
}

INSTANTIATE_TEST_SUITE_P(Lockstep, FaultMatrix, ::testing::ValuesIn(fault_matrix()), name);

TEST(FaultInjector, RejectsUnknownKindsAndExpectations) {
  FaultSpec f;
  f.type = "gremlins";
  EXPECT_THROW(FaultInjector({f}), std::invalid_argument);
  f.type = "camera_drop";
  f.expect = "panic";
  EXPECT_THROW(FaultInjector({f}), std::invalid_argument);
  f.expect = "hold_recover|manual";
  EXPECT_NO_THROW(FaultInjector({f}));
}

}  // namespace
}  // namespace homeward::hil
