// homeward-gcs as the operator runs it: `homeward-gcs --key K upload ROUTE.waypoints` against a
// companion's ground link on a real UDP socket. The exit code is what a script relies on: 0
// once the autopilot accepted the mission, 1 when it refused it or nobody answered; the mission
// that arrives is the file's.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/gcs/waypoint_file.hpp"

namespace homeward::control {
namespace {

namespace fs = std::filesystem;

std::string write_key(const std::string& name, const std::string& hex) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << hex << "\n";
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace);
  return path;
}

const std::string kHex(64, 'a');

std::string write_route() {
  const std::string path = ::testing::TempDir() + "homeward_gcs_route.waypoints";
  std::ofstream(path) << "QGC WPL 110\n"
                      << "0\t1\t0\t16\t0\t0\t0\t0\t50.2717\t-111.1760\t0\t1\n"
                      << "1\t0\t2\t178\t1\t6\t-1\t0\t0\t0\t0\t1\n"
                      << "2\t0\t3\t22\t0\t0\t0\t0\t50.2717\t-111.1760\t12\t1\n"
                      << "3\t0\t3\t16\t0\t0\t0\t0\t50.2720\t-111.1755\t12\t1\n"
                      << "4\t0\t3\t16\t0\t0\t0\t0\t50.2724\t-111.1755\t12\t1\n";
  return path;
}

struct Upload {
  int exit_code = -1;
  bool got_mission = false;
  drivers::mission::Mission mission;
};

// The companion's end in this process; the autopilot's verdict is `verdict`.
Upload upload(const std::string& station_key, const std::string& companion_key, uint8_t verdict) {
  GroundLink link(GroundLinkConfig{}, drivers::mavlink::read_signing_key_file(companion_key));
  drivers::UdpSocket vehicle("127.0.0.1:0");
  const std::string address = "127.0.0.1:" + std::to_string(vehicle.local_port());
  const std::string route = write_route();
  const pid_t pid = fork();
  if (pid == 0) {
    execl(HOMEWARD_GCS_BIN, HOMEWARD_GCS_BIN, "--key", station_key.c_str(), "--vehicle",
          address.c_str(), "--bind", "127.0.0.1:0", "upload", route.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  Upload run;
  uint8_t buf[4096];
  std::vector<uint8_t> out;
  const int64_t until = monotonic_now_ns() + 30 * kNsPerSecond;
  int status = 0;
  while (monotonic_now_ns() < until) {
    for (std::size_t n; (n = vehicle.receive(buf, sizeof(buf), 10)) > 0;) {
      link.on_bytes(buf, n, monotonic_now_ns());
    }
    if (link.take_mission(run.mission)) {
      run.got_mission = true;
      link.on_mission_result(verdict, run.mission.count);  // the autopilot's answer, relayed
    }
    out.clear();
    link.produce(monotonic_now_ns(), out);
    vehicle.send(out.data(), out.size());  // to whoever sent last: the station
    if (waitpid(pid, &status, WNOHANG) == pid) {
      run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      return run;
    }
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return run;
}

TEST(GcsTool, UploadExitsZeroOnceTheAutopilotAcceptedTheFilesMission) {
  const std::string key = write_key("homeward_gcs_key", kHex);
  const Upload r = upload(key, key, drivers::mission::kResultAccepted);
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_TRUE(r.got_mission);
  const auto expected = gcs::read_waypoint_file(write_route());
  ASSERT_EQ(r.mission.count, expected.count);
  EXPECT_EQ(r.mission.count, 4) << "the home line is not uploaded";
  for (int i = 0; i < expected.count; ++i) {
    EXPECT_EQ(r.mission.items[i].command, expected.items[i].command);
    EXPECT_EQ(r.mission.items[i].x, expected.items[i].x);
    EXPECT_EQ(r.mission.items[i].y, expected.items[i].y);
  }
}

TEST(GcsTool, UploadExitsOneWhenTheAutopilotRefusesIt) {
  const std::string key = write_key("homeward_gcs_key2", kHex);
  const Upload r = upload(key, key, drivers::mission::kResultUnsupported);
  EXPECT_TRUE(r.got_mission);
  EXPECT_EQ(r.exit_code, 1);
}

TEST(GcsTool, AStationWithAnotherKeyGetsNoAnswerAndUploadsNothing) {
  const std::string companion = write_key("homeward_gcs_key3", kHex);
  const std::string other = write_key("homeward_gcs_key4", std::string(64, 'b'));
  const Upload r = upload(other, companion, drivers::mission::kResultAccepted);
  EXPECT_FALSE(r.got_mission);
  EXPECT_EQ(r.exit_code, 1);
}

// `status --json` against a companion that signs with companion_key; returns what it printed.
std::string status_json(const std::string& station_key, const std::string& companion_key) {
  GroundLink link(GroundLinkConfig{}, drivers::mavlink::read_signing_key_file(companion_key));
  drivers::UdpSocket vehicle("127.0.0.1:0");
  const std::string address = "127.0.0.1:" + std::to_string(vehicle.local_port());
  const std::string out_path = ::testing::TempDir() + "homeward_gcs_status.json";
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    execl(HOMEWARD_GCS_BIN, HOMEWARD_GCS_BIN, "--key", station_key.c_str(), "--vehicle",
          address.c_str(), "--bind", "127.0.0.1:0", "status", "--json",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  uint8_t buf[4096];
  std::vector<uint8_t> out;
  int status = 0;
  const int64_t until = monotonic_now_ns() + 10 * kNsPerSecond;
  while (monotonic_now_ns() < until && waitpid(pid, &status, WNOHANG) != pid) {
    for (std::size_t n; (n = vehicle.receive(buf, sizeof(buf), 10)) > 0;) {
      link.on_bytes(buf, n, monotonic_now_ns());
    }
    out.clear();
    link.produce(monotonic_now_ns(), out);
    vehicle.send(out.data(), out.size());
  }
  std::ifstream in(out_path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A station with the wrong key hears frames it cannot trust: it must say so, not "not heard",
// and never claim a state it was not told.
TEST(GcsTool, AWrongKeyIsNamedAndNoStateIsClaimed) {
  const std::string companion = write_key("homeward_gcs_key5", kHex);
  const std::string other = write_key("homeward_gcs_key6", std::string(64, 'c'));
  const std::string json = status_json(other, companion);
  EXPECT_NE(json.find("\"heard\": false"), std::string::npos) << json;
  EXPECT_NE(json.find("\"state\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("WRONG KEY?"), std::string::npos) << json;
  const std::string right = status_json(companion, companion);
  EXPECT_NE(right.find("\"heard\": true"), std::string::npos) << right;
  EXPECT_NE(right.find("\"state\": \"IDLE\""), std::string::npos) << right;
}

}  // namespace
}  // namespace homeward::control
