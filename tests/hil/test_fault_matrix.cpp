// The safety case, fault by fault: each kind of the matrix injected into the short lockstep
// mission (config/scenarios/faults-base.yaml). What a user would see go wrong: a fault that is
// noticed late or not at all, a wrong reaction (a HOLD that never recovers, no failsafe when
// control dies), a vehicle that does not get home when it should, a damaged map.

#include <gtest/gtest.h>

#include <filesystem>
#include <ostream>

#include "homeward/common/clock.hpp"
#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/fault_matrix.hpp"
#include "homeward/hil/px4_sitl_config.hpp"
#include "homeward/hil/sitl_config.hpp"

#ifndef HOMEWARD_SOURCE_DIR
#error "HOMEWARD_SOURCE_DIR must be defined"
#endif

namespace homeward::hil {

// How GoogleTest names an entry in its output (instead of dumping its bytes).
void PrintTo(const MatrixEntry& e, std::ostream* os) {
  *os << e.fault.type << " (expect " << e.fault.expect << ")";
}

namespace {

Scenario base_for(const std::string& profile) {
  return load_scenario(std::string(HOMEWARD_SOURCE_DIR) + "/config/scenarios/" +
                       (profile == "px4" ? "faults-base-px4.yaml" : "faults-base.yaml"));
}

// The rows where PX4's firmware behaves otherwise than ArduPilot's: the offboard-loss failsafe
// (COM_OF_LOSS_T, COM_OBL_RC_ACT), the mode a pilot or the autopilot switches to, the position
// failsafe of a GPS loss (COM_POSCTL_NAVL's ALTCTL, which a pilot's ALTCTL must not pass for),
// and the authority and telemetry rows. The whole matrix on PX4 is homeward-mission --faults all
// --scenario config/scenarios/faults-base-px4.yaml.
std::vector<MatrixEntry> px4_rows() {
  std::vector<MatrixEntry> rows;
  for (const auto& e : fault_matrix(base_for("px4").autopilot)) {
    const std::string& t = e.fault.type;
    if (t == "control_kill" || t == "autopilot_failsafe_land" || t == "gps_loss_early" ||
        is_pilot_fault(t) || t == "attitude_stream_stop" || t == "telemetry_nan" ||
        t == "foreign_heartbeat" || t == "return_without_map") {
      rows.push_back(e);
    }
  }
  return rows;
}

// Rows against ArduPilot's own firmware (SITL): the companion dying (GUID_TIMEOUT levels the
// vehicle in GUIDED_NOGPS), the pilot's mode switches (the firmware's HEARTBEAT tells homeward)
// and its ATTITUDE stream stopped on the companion's port. The rest: homeward-mission --faults
// KINDS --autopilot sitl.
std::vector<MatrixEntry> sitl_rows() {
  std::vector<MatrixEntry> rows;
  for (const auto& e : fault_matrix(base_for("ardupilot").autopilot)) {
    if (e.fault.type == "control_kill" || is_pilot_fault(e.fault.type) ||
        e.fault.type == "attitude_stream_stop") {
      rows.push_back(e);
    }
  }
  return rows;
}

// The rows that touch the hand-over from learn to return, with perception's worker, loader and
// refinement on their own threads as homeward-perception runs them (bench.perception: threaded;
// each localization applied a fixed number of frames late, deterministically). The whole matrix
// threaded: homeward-mission --faults all --perception threaded.
std::vector<MatrixEntry> threaded_rows() {
  std::vector<MatrixEntry> rows;
  for (const auto& e : fault_matrix(base_for("ardupilot").autopilot)) {
    const std::string& t = e.fault.type;
    if (t == "gps_loss_early" || t == "perception_kill" || t == "perception_kill_learn" ||
        t == "camera_drop" || t == "snapshot_jump" || t == "snapshot_jump_behind" ||
        t == "operator_hold" || t == "return_denied_in_learn" || is_pilot_fault(t)) {
      rows.push_back(e);
    }
  }
  return rows;
}

// Rows against PX4's own firmware (PX4 SITL): the companion dying (COM_OF_LOSS_T, then
// COM_OBL_RC_ACT's mode without a position) and the pilot's mode switch in the return. The
// rest: homeward-mission --faults KINDS --autopilot px4-sitl --scenario
// config/scenarios/faults-base-px4.yaml.
std::vector<MatrixEntry> px4_sitl_rows() {
  std::vector<MatrixEntry> rows;
  for (const auto& e : fault_matrix(base_for("px4").autopilot)) {
    if (e.fault.type == "control_kill" || e.fault.type == "pilot_takeover") {
      rows.push_back(e);
    }
  }
  return rows;
}

class FaultMatrix : public ::testing::TestWithParam<MatrixEntry> {};
class FaultMatrixPx4Sitl : public ::testing::TestWithParam<MatrixEntry> {};
class FaultMatrixThreaded : public ::testing::TestWithParam<MatrixEntry> {};
class FaultMatrixPx4 : public ::testing::TestWithParam<MatrixEntry> {};
class FaultMatrixSitl : public ::testing::TestWithParam<MatrixEntry> {};

void fly(const MatrixEntry& e, const std::string& profile, const std::string& backend = "sim",
         const std::string& perception = "inline") {
  if (e.realtime_only) {
    GTEST_SKIP() << e.fault.type << " needs the real-time bench (homeward-mission --realtime)";
  }
  Scenario base = base_for(profile);
  base.autopilot.backend = backend;
  base.perception = perception;
  if (backend == "sitl" && profile == "ardupilot" &&
      find_ardupilot_sitl(base.autopilot.sitl).empty()) {
    GTEST_SKIP() << "ArduPilot SITL not found: set HOMEWARD_ARDUPILOT_SITL to the arducopter "
                    "binary (or place it at ../shared/tools/ardupilot-sitl/)";
  }
  if (backend == "sitl" && profile == "px4" && find_px4_sitl(base.autopilot.px4_sitl).empty()) {
    GTEST_SKIP() << "PX4 SITL not found: set HOMEWARD_PX4_SITL to the px4 binary (or place it "
                    "at ../shared/tools/px4-sitl/bin/px4)";
  }
  if (backend == "sitl" && profile == "px4") {
    // The CI mission flies PX4's onboard UDP link; these rows fly a serial line to PX4's own
    // `mavlink start -d` instance, as a flight controller's TELEM2 carries it.
    base.autopilot.px4_sitl.companion = "serial";
  }
  MissionOptions options;
  options.out_dir = (std::filesystem::temp_directory_path() /
                     ("homeward-fault-matrix-" + profile + "-" + backend + "-" + perception))
                        .string();
  options.progress = false;
  const MatrixResult r = run_fault_entry(base, e, options, false);
  const FaultRecord& f = r.record;
  EXPECT_TRUE(f.map_intact || e.fault.type == "map_corrupt") << "the map was damaged";
  EXPECT_TRUE(r.detected_in_time) << "detected after " << f.detected_after_ms << " ms, limit "
                                  << e.detect_within_ms << " ms";
  EXPECT_TRUE(f.pass) << "expected " << f.expected << ", observed " << f.observed << " ("
                      << f.action << " after " << f.acted_after_ms << " ms), result " << f.result;
  if (e.manual_within_ms >= 0.0) {
    EXPECT_GE(f.manual_after_ms, 0.0) << "control never went MANUAL";
    EXPECT_LE(f.manual_after_ms, e.manual_within_ms);
  }
  if (e.takeover) {
    EXPECT_EQ(f.mode_requests_after_takeover, 0) << "homeward asked the autopilot for a mode "
                                                    "after the pilot or the autopilot took over";
  }
  EXPECT_TRUE(r.pass);
}

TEST_P(FaultMatrix, IsDetectedInTimeAndHandledAsExpected) { fly(GetParam(), "ardupilot"); }
TEST_P(FaultMatrixPx4, IsDetectedInTimeAndHandledAsExpected) { fly(GetParam(), "px4"); }
TEST_P(FaultMatrixThreaded, IsDetectedInTimeAndHandledAsExpected) {
  fly(GetParam(), "ardupilot", "sim", "threaded");
}
TEST_P(FaultMatrixSitl, IsDetectedInTimeAndHandledAsExpected) {
  fly(GetParam(), "ardupilot", "sitl");
}
TEST_P(FaultMatrixPx4Sitl, IsDetectedInTimeAndHandledAsExpected) { fly(GetParam(), "px4", "sitl"); }

std::string name(const ::testing::TestParamInfo<MatrixEntry>& info) {
  return info.param.fault.type;
}

INSTANTIATE_TEST_SUITE_P(Lockstep, FaultMatrix,
                         ::testing::ValuesIn(fault_matrix(base_for("ardupilot").autopilot)), name);
INSTANTIATE_TEST_SUITE_P(LockstepPx4, FaultMatrixPx4, ::testing::ValuesIn(px4_rows()), name);
INSTANTIATE_TEST_SUITE_P(LockstepPx4Sitl, FaultMatrixPx4Sitl, ::testing::ValuesIn(px4_sitl_rows()),
                         name);
INSTANTIATE_TEST_SUITE_P(LockstepThreaded, FaultMatrixThreaded,
                         ::testing::ValuesIn(threaded_rows()), name);
INSTANTIATE_TEST_SUITE_P(LockstepSitl, FaultMatrixSitl, ::testing::ValuesIn(sitl_rows()), name);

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

// A fault after the learn's start waits for it however long the autopilot's takeoff takes, and a
// second LEARN (a HOLD resumed into it) does not move it.
TEST(FaultInjector, LearnAnchoredFaultCountsFromTheFirstLearn) {
  FaultSpec f;
  f.type = "gps_loss_early";
  f.after = "learn";
  f.at_s = 4.5;
  FaultInjector faults({f});
  faults.count_start_from_mission();
  faults.on_mission_started(seconds_to_ns(1.0));
  EXPECT_FALSE(faults.gps_lost_early(seconds_to_ns(30.0))) << "started without a learn";
  faults.on_learn_started(seconds_to_ns(40.0));
  EXPECT_FALSE(faults.gps_lost_early(seconds_to_ns(44.4)));
  faults.on_learn_started(seconds_to_ns(44.0));
  EXPECT_TRUE(faults.gps_lost_early(seconds_to_ns(44.5)));
}

}  // namespace
}  // namespace homeward::hil
