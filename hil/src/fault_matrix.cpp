#include "homeward/hil/fault_matrix.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "homeward/hil/fault_injector.hpp"
#include "homeward/hil/realtime_mission.hpp"

namespace homeward::hil {

namespace {

MatrixEntry entry(const std::string& type, const std::string& after, double at_s, double duration_s,
                  const std::string& expect, double detect_within_ms, double magnitude = 0.0) {
  MatrixEntry e;
  e.fault.type = type;
  e.fault.after = after;
  e.fault.at_s = at_s;
  e.fault.duration_s = duration_s;
  e.fault.expect = expect;
  e.fault.magnitude = magnitude;
  e.detect_within_ms = detect_within_ms;
  return e;
}

}  // namespace

std::vector<MatrixEntry> fault_matrix(const SimAutopilotConfig& firmware) {
  // Timeouts of config/control.yaml's safety section, plus one control period (20 ms) and, for
  // what travels in snapshots, perception's 40 ms.
  constexpr double kTick = 20.0, kPerception = 40.0;
  const bool px4 = firmware.profile == "px4";
  // A dead control process: the firmware's own offboard-loss timeout (GUID_TIMEOUT, or
  // COM_OF_LOSS_T) after the last setpoint.
  const double offboard_loss =
      1000.0 * (px4 ? firmware.params.of_loss_timeout_s : firmware.params.guid_timeout_s) + kTick;
  // A mode change reaches homeward in the next HEARTBEAT (1 Hz, both firmwares), and homeward
  // acts on it within one control period.
  constexpr double kHeartbeat = 1000.0;
  const double stale = 500.0 + kTick;               // snapshot_hold_s
  const double weak = 600.0 + kTick + kPerception;  // localization_hold_s
  const double autopilot = 1500.0 + kTick;          // autopilot_timeout_s
  const double gimbal = 3000.0 + kTick;             // gimbal_timeout_s (DroneCAN's OFFLINE_TIMEOUT)
  const double op = 5000.0 + kTick;                 // operator_timeout_s
  const double gimbal_status = 500.0 + 100.0 + kTick;  // gimbal_status_timeout_s + a 10 Hz Status
  const double attitude = 300.0 + kTick + kTick;       // attitude_timeout_s + a 50 Hz ATTITUDE
  std::vector<MatrixEntry> m = {
      // Snapshots already on their way (perception's latency) still arrive after the kill.
      entry("perception_kill", "return", 3, 1.0, "hold_recover", stale + kPerception),
      entry("perception_stall", "return", 3, 1.0, "hold_recover", stale + kPerception),
      entry("snapshot_nan", "return", 3, 1.0, "hold_recover", kTick + kPerception),
      entry("snapshot_jump", "return", 3, 1.0, "hold_recover", kTick + kPerception, 5.0),
      entry("snapshot_no_inliers", "return", 3, 1.5, "hold_recover", weak),
      entry("camera_drop", "return", 3, 1.0, "hold_recover", stale + kPerception),
      entry("camera_freeze", "return", 3, 1.0, "hold_recover", stale + kPerception),
      entry("camera_black", "return", 3, 1.5, "hold_recover", weak),
      entry("serial_cut", "return", 3, 3.0, "autopilot_failsafe", autopilot),
      entry("serial_garbage", "return", 3, 5.0, "continue", -1.0),
      entry("serial_loss", "return", 3, 5.0, "continue", -1.0),
      entry("can_silent", "return", 3, 4.0, "hold_recover", gimbal),
      entry("can_garbage", "return", 3, 5.0, "continue", -1.0),
      entry("gimbal_offline", "return", 3, 4.0, "hold_recover", gimbal),
      entry("operator_link_loss", "return", 1, 6.0, "continue", op),
      // From the learn's start, so that every autopilot's return has the same 4.5 s of map
      // (ArduPilot's takeoff takes 6 s more of a mission's first seconds than the simulation's).
      entry("gps_loss_early", "learn", 4.5, 0.0, "continue", -1.0),
      entry("disk_full", "start", 8.5, 2.0, "continue", -1.0),
      // Killed mid-route under GPS: the new process joins its map to the one on disk.
      entry("perception_kill_learn", "start", 8.0, 2.0, "continue", -1.0),
      entry("map_corrupt", "return", 0.5, 0.0, "continue", -1.0),
      entry("control_kill", "return", 3, 0.0, "autopilot_failsafe", offboard_loss),
      entry("cpu_stress", "return", 1, 20.0, "continue", -1.0),
      entry("wind_gust", "return", 3, 4.0, "continue|hold_recover", -1.0, 12.0),
      entry("pilot_takeover", "return", 3, 0.0, "manual", kHeartbeat + kTick),
      entry("autopilot_failsafe_land", "return", 3, 0.0, "autopilot_failsafe", kTick),
      entry("gps_return_mid_return", "return", 3, 0.0, "continue", -1.0),
      entry("snapshot_jump_behind", "return", 3, 1.0, "hold_recover", kTick + kPerception),
      entry("gimbal_status_stale", "return", 3, 2.0, "hold_recover", gimbal_status),
      entry("operator_hold", "return", 3, 6.0, "hold_recover", -1.0),
      entry("ground_reflect", "return", 1, 6.0, "continue", op),
      // The pilot always wins: each switch reaches homeward in the next HEARTBEAT.
      entry("pilot_althold_after_gps_loss", "gps_loss", 0.2, 0.0, "manual", kHeartbeat + kTick),
      entry("pilot_mode_while_offboard_pending", "return", 0.3, 0.0, "manual", kHeartbeat + kTick),
      entry("pilot_stabilize_mid_return", "return", 5, 0.0, "manual", kHeartbeat + kTick),
      // ATTITUDE at 50 Hz: the last one up to a period before the stop.
      entry("attitude_stream_stop", "return", 3, 3.0, "manual", attitude),
      entry("telemetry_nan", "return", 3, 0.0, "continue", -1.0),
      entry("foreign_heartbeat", "return", 1, 10.0, "continue", -1.0),
      entry("return_without_map", "bench", 0.5, 2.0, "continue", -1.0),
      // The operator's return while the autopilot's link is down mid-learn: denied, and the
      // map goes on to the route's end, where GPS fails and the vehicle comes home.
      entry("return_denied_in_learn", "start", 6.5, 3.0, "continue", -1.0),
      entry("roudi_kill", "return", 10, 0.0, "continue|hold_recover|manual", -1.0),
  };
  for (auto& e : m) {
    const std::string& t = e.fault.type;
    e.realtime_only = t == "cpu_stress" || t == "roudi_kill";
    // The processes' content (snapshots, the companion's own ground frames) is not reachable.
    e.lockstep_only = t.rfind("snapshot_", 0) == 0 || t == "ground_reflect";
    e.takeover = is_takeover_fault(t);
    e.manual_within_ms = e.takeover                    ? kHeartbeat + kTick
                         : t == "attitude_stream_stop" ? attitude
                                                       : -1.0;
    e.in_flight_frame = t == "camera_drop" || t == "camera_freeze";
  }
  return m;
}

MatrixResult run_fault_entry(const Scenario& base, const MatrixEntry& e,
                             const MissionOptions& options, bool realtime) {
  MatrixResult r;
  r.entry = e;
  if (realtime ? e.lockstep_only : e.realtime_only) {
    r.skipped = realtime ? "lockstep only" : "real time only";
    r.record.type = e.fault.type;
    r.record.expected = e.fault.expect;
    r.pass = true;
    return r;
  }
  Scenario sc = base;
  sc.name = base.name + "+" + e.fault.type;
  sc.faults = {e.fault};
  MissionOptions o = options;
  o.out_dir = options.out_dir + "/" + e.fault.type;
  const MissionOutcome out = realtime ? run_realtime_mission(sc, o) : run_lockstep_mission(sc, o);
  r.record = out.record.faults.empty() ? FaultRecord{} : out.record.faults.front();
  // In real time the runner injects on its own 50 Hz tick, up to one tick after the nominal
  // start from which detection is timed.
  double limit = e.detect_within_ms + (realtime ? 20.0 : 0.0);
  // PX4's firmware reports over MAVLink, whose threads run on the wall clock: commander's
  // "Failsafe activated" after COM_OF_LOSS_T 1 s came 1.06 s after the last target (SITL on
  // the bench), its HEARTBEATs as late. The bench allows that path 100 ms.
  if (base.autopilot.backend == "sitl" && base.autopilot.profile == "px4" &&
      e.detect_within_ms >= 0.0) {
    limit += 100.0;
  }
  if (realtime && e.in_flight_frame && !out.record.perception_frame_ms.empty()) {
    std::vector<double> latency = out.record.perception_frame_ms;
    std::sort(latency.begin(), latency.end());
    const double p99 = latency[static_cast<std::size_t>(0.99 * (latency.size() - 1))];
    limit += std::max(0.0, p99 - 40.0);  // the measured pipeline instead of the nominal 40 ms
  }
  r.limit_ms = e.detect_within_ms < 0.0 ? -1.0 : limit;
  r.detected_in_time = e.detect_within_ms < 0.0 ||
                       (r.record.detected_after_ms >= 0.0 && r.record.detected_after_ms <= limit);
  // A takeover: MANUAL once the mode change is reported, and never a mode request after it.
  const bool takeover_ok = !e.takeover || r.record.mode_requests_after_takeover == 0;
  const bool manual_in_time =
      e.manual_within_ms < 0.0 ||
      (r.record.manual_after_ms >= 0.0 &&
       r.record.manual_after_ms <= e.manual_within_ms + (realtime ? 20.0 : 0.0));
  r.pass = r.record.pass && r.detected_in_time && takeover_ok && manual_in_time;
  return r;
}

namespace {

// One process per real-time mission (iceoryx's runtime is per process): a child flies it and
// leaves its record in a file, one field per line, which the parent reads back.
void write_result_file(const std::string& file, const MatrixResult& r) {
  std::ofstream(file) << r.record.observed << "\n"
                      << r.record.detected_after_ms << "\n"
                      << r.record.acted_after_ms << "\n"
                      << r.record.action << "\n"
                      << r.record.map_intact << "\n"
                      << r.record.result << "\n"
                      << r.record.pass << "\n"
                      << r.limit_ms << "\n"
                      << r.detected_in_time << "\n"
                      << r.record.manual_after_ms << " " << r.record.mode_requests_after_takeover
                      << " " << r.record.hold_drift_m << " " << r.record.hold_speed_mps << " "
                      << r.record.failsafe_drift_m << " " << r.record.map_coverage << "\n";
}

MatrixResult read_result_file(const std::string& file, const MatrixEntry& e) {
  MatrixResult r;
  r.entry = e;
  r.record.type = e.fault.type;
  r.record.expected = e.fault.expect;
  std::ifstream in(file);
  std::getline(in, r.record.observed);
  in >> r.record.detected_after_ms >> r.record.acted_after_ms;
  in.ignore();
  std::getline(in, r.record.action);
  in >> r.record.map_intact;
  in.ignore();
  std::getline(in, r.record.result);
  in >> r.record.pass >> r.limit_ms >> r.detected_in_time;  // judged by the child
  in >> r.record.manual_after_ms >> r.record.mode_requests_after_takeover >>
      r.record.hold_drift_m >> r.record.hold_speed_mps >> r.record.failsafe_drift_m >>
      r.record.map_coverage;
  if (!in) {
    r.record.observed = "the mission process failed";
    r.record.pass = false;
  }
  r.pass = r.record.pass && r.detected_in_time;
  return r;
}

MatrixResult run_fault_entry_in_child(const Scenario& base, const MatrixEntry& e,
                                      const MissionOptions& options) {
  const std::string file = options.out_dir + "/" + e.fault.type + ".result";
  const pid_t pid = fork();
  if (pid == 0) {
    write_result_file(file, run_fault_entry(base, e, options, true));
    std::fflush(stdout);
    std::exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return read_result_file(file, e);
}

void print_result(const MatrixResult& r) {
  std::printf(
      "    %s: observed %s, detected after %.0f ms, acted after %.0f ms (%s), map %s (%.0f%% of "
      "the route flown in LEARN), result %s: %s\n",
      r.entry.fault.type.c_str(), r.skipped.empty() ? r.record.observed.c_str() : "-",
      r.record.detected_after_ms, r.record.acted_after_ms, r.record.action.c_str(),
      r.record.map_intact ? "intact" : "DAMAGED", 100.0 * r.record.map_coverage,
      r.record.result.c_str(), !r.skipped.empty() ? r.skipped.c_str() : (r.pass ? "pass" : "FAIL"));
  std::fflush(stdout);
}

void write_matrix_json(const std::string& path, const std::vector<MatrixResult>& results,
                       bool realtime, const Scenario& base) {
  std::ofstream json(path);
  json << "[\n";
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    std::string f = fault_json(r.record);
    f.pop_back();  // the closing brace: add the matrix's own fields
    json << "  " << f << ", \"detect_within_ms\": "
         << (r.limit_ms < 0.0 ? std::string("null") : std::to_string(r.limit_ms))
         << ", \"detected_in_time\": " << (r.detected_in_time ? "true" : "false")
         << ", \"skipped\": " << (r.skipped.empty() ? "null" : "\"" + r.skipped + "\"")
         << ", \"matrix_pass\": " << (r.pass ? "true" : "false") << ", \"backend\": \""
         << base.autopilot.backend << "\", \"perception\": \""
         << (realtime ? "process" : base.perception) << "\"}"
         << (i + 1 < results.size() ? ",\n" : "\n");
  }
  json << "]\n";
}

std::string milliseconds_cell(double v) {
  return v < 0.0 ? std::string("-") : std::to_string(static_cast<int>(v)) + " ms";
}

std::string metres_cell(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.1f m", v);
  return v < 0.0 ? std::string("-") : std::string(b);
}

std::string markdown_row(const MatrixResult& r) {
  std::string expect = r.entry.fault.expect;  // '|' would split the table's cell
  for (std::size_t k; (k = expect.find('|')) != std::string::npos;) {
    expect.replace(k, 1, " or ");
  }
  const std::string requests = r.record.mode_requests_after_takeover < 0
                                   ? "-"
                                   : std::to_string(r.record.mode_requests_after_takeover);
  char line[768];
  std::snprintf(line, sizeof(line),
                "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n",
                r.entry.fault.type.c_str(), expect.c_str(),
                r.skipped.empty() ? r.record.observed.c_str() : r.skipped.c_str(),
                milliseconds_cell(r.record.detected_after_ms).c_str(),
                milliseconds_cell(r.limit_ms).c_str(),
                milliseconds_cell(r.record.acted_after_ms).c_str(), r.record.action.c_str(),
                milliseconds_cell(r.record.manual_after_ms).c_str(), requests.c_str(),
                metres_cell(r.record.hold_drift_m).c_str(),
                metres_cell(r.record.failsafe_drift_m).c_str(), r.record.map_intact ? "yes" : "NO",
                r.record.result.c_str(), !r.skipped.empty() ? "skipped" : (r.pass ? "yes" : "NO"));
  return line;
}

void write_matrix_markdown(const std::string& path, const std::vector<MatrixResult>& results,
                           const Scenario& base, bool realtime) {
  std::ofstream md(path);
  md << "# Fault matrix (" << (realtime ? "real time" : "lockstep, perception " + base.perception)
     << ", " << base.name << ", " << base.autopilot.profile << ", autopilot "
     << base.autopilot.backend << ")\n\n"
     << "| fault | expected | observed | detected after | limit | acted after | action | "
        "MANUAL after | mode requests after | HOLD drift | failsafe drift | map intact | result "
        "| pass |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : results) {
    md << markdown_row(r);
  }
}

bool wanted(const MatrixEntry& e, const std::vector<std::string>& types) {
  return types.empty() || std::find(types.begin(), types.end(), e.fault.type) != types.end();
}

}  // namespace

std::vector<MatrixResult> run_fault_matrix(const Scenario& base, const MissionOptions& options,
                                           bool realtime, const std::vector<std::string>& types) {
  std::filesystem::create_directories(options.out_dir);
  std::vector<MatrixResult> results;
  for (const auto& e : fault_matrix(base.autopilot)) {
    if (!wanted(e, types)) {
      continue;
    }
    std::printf("--- fault %s (expect %s)\n", e.fault.type.c_str(), e.fault.expect.c_str());
    std::fflush(stdout);
    results.push_back(realtime && !e.lockstep_only ? run_fault_entry_in_child(base, e, options)
                                                   : run_fault_entry(base, e, options, realtime));
    print_result(results.back());
  }
  write_matrix_json(options.out_dir + "/faults.json", results, realtime, base);
  write_matrix_markdown(options.out_dir + "/faults.md", results, base, realtime);
  return results;
}

}  // namespace homeward::hil
