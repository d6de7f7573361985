// The bad-input suite: every shipped tool, given what a new user or a hostile tester would give
// it (configs, scenarios, waypoint files, keys, datasets, maps, flight logs, full disks, command
// lines), run as a user runs it: through the shell, in a folder of the user's own files. Each
// case must end within its timeout (a hang is a failure), inside an address-space limit (a
// runaway allocation is a failure), with a non-zero exit and a message that says what was
// wrong; and every file that was there before must be there after, byte for byte.
//
// The cases that need RouDi, the shared data or a firmware are tested where those are; these
// need nothing but the build.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../flightlog/crafted_ulog.hpp"

namespace homeward {
namespace {

namespace fs = std::filesystem;

constexpr int kTimeout_s = 60;                // far beyond any refusal; a hang ends here
constexpr rlim_t kAddressSpace = 4ull << 30;  // beyond any tool's need for these inputs

struct Outcome {
  int status = -1;     // exit status; -1 if killed by a signal or the timeout
  int signal = 0;      // the signal that ended it, if one did
  bool hung = false;   // still running at the timeout (then killed)
  std::string output;  // stdout and stderr together
};

// Runs command through bash in dir, in a process group of its own, with the address-space
// limit, and kills the group at the timeout.
Outcome run_hostile(const std::string& command, const fs::path& dir) {
  const fs::path out = dir.parent_path() / (dir.filename().string() + ".output");
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const rlimit as{kAddressSpace, kAddressSpace};
    setrlimit(RLIMIT_AS, &as);
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    const int null = ::open("/dev/null", O_RDONLY);
    dup2(null, 0);
    if (chdir(dir.c_str()) != 0) {
      _exit(127);
    }
    execl("/bin/bash", "bash", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  Outcome o;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kTimeout_s);
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      o.hung = true;
      kill(-pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(-pid, SIGKILL);  // anything it left running
  if (WIFEXITED(status)) {
    o.status = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    o.signal = WTERMSIG(status);
  }
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  o.output = text.str();
  return o;
}

// Every regular file under dir and its bytes (FIFOs and devices are left unread).
std::map<std::string, std::string> files_under(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && !e.is_symlink()) {
      std::ifstream in(e.path(), std::ios::binary);
      std::stringstream bytes;
      bytes << in.rdbuf();
      files[fs::relative(e.path(), dir).string()] = bytes.str();
    }
  }
  return files;
}

// The user's folder of a case: a small KITTI dataset (a random texture seen 4 px apart by the
// two eyes, moving 2 px a frame), a trajectory and a mission report from earlier runs.
class Sandbox {
 public:
  explicit Sandbox(const std::string& name)
      : dir_(fs::path(::testing::TempDir()) /
             ("homeward_bad_input_" + name + "_" + std::to_string(getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "data" / "image_0");
    fs::create_directories(dir_ / "data" / "image_1");
    cv::Mat texture(96, 160, CV_8UC1);
    cv::RNG rng(1);
    rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.8);
    for (int i = 0; i < 4; ++i) {
      char file[16];
      std::snprintf(file, sizeof(file), "%06d.png", i);
      cv::imwrite((dir_ / "data" / "image_0" / file).string(),
                  texture(cv::Rect(10 + 2 * i, 0, 128, 96)));
      cv::imwrite((dir_ / "data" / "image_1" / file).string(),
                  texture(cv::Rect(14 + 2 * i, 0, 128, 96)));
    }
    write("data/calib.txt",
          "P0: 100 0 64 0 0 100 48 0 0 0 1 0\nP1: 100 0 64 -12 0 100 48 0 0 0 1 0\n");
    write("previous.tum", "a trajectory from an earlier run\n");
    write("report/report.json", "{\"scenario\": \"an earlier mission\"}\n");
    write("report/cross_track.png", "drawn from ground truth\n");
  }
  ~Sandbox() {
    fs::remove_all(dir_);
    fs::remove(dir_.parent_path() / (dir_.filename().string() + ".output"));
  }
  void write(const std::string& name, const std::string& text) const {
    fs::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

struct Case {
  std::string name;
  std::function<void(const Sandbox&)> setup;  // the hostile input, beside the user's files
  std::string command;                        // $B: the tools' folder
  std::string says;                           // part of the message
};

std::string bin() { return HOMEWARD_BIN_DIR; }

void expect_refused_cleanly(const Case& c) {
  Sandbox box(c.name);
  if (c.setup) {
    c.setup(box);
  }
  const auto before = files_under(box.dir());
  std::string command = c.command;
  for (std::size_t at; (at = command.find("$B")) != std::string::npos;) {
    command.replace(at, 2, bin());
  }
  const Outcome o = run_hostile(command, box.dir());
  EXPECT_FALSE(o.hung) << c.name << ": still running after " << kTimeout_s << " s\n" << o.output;
  EXPECT_EQ(o.signal, 0) << c.name << ": ended by signal " << o.signal << " (a crash, or the "
                         << "address-space limit)\n"
                         << o.output;
  EXPECT_GT(o.status, 0) << c.name << ": a bad input reported success\n" << o.output;
  EXPECT_NE(o.output.find(c.says), std::string::npos)
      << c.name << ": expected the message to say '" << c.says << "'\n"
      << o.output;
  // What the user read: the line that says it.
  const auto at = o.output.find(c.says);
  if (at != std::string::npos) {
    const auto from = o.output.rfind('\n', at);
    const auto to = o.output.find('\n', at);
    std::printf("%-28s exit %d: %s\n", c.name.c_str(), o.status,
                o.output.substr(from == std::string::npos ? 0 : from + 1, to - from - 1).c_str());
  }
  const auto after = files_under(box.dir());
  for (const auto& [path, bytes] : before) {
    const auto it = after.find(path);
    EXPECT_TRUE(it != after.end() && it->second == bytes)
        << c.name << ": " << path << (it == after.end() ? " was removed" : " was changed");
  }
}

void fifo(const Sandbox& box, const std::string& name) {
  ASSERT_EQ(mkfifo((box.dir() / name).c_str(), 0600), 0);
}

const std::string kRoute = "route: {altitude_m: 12, waypoints: [[0, 0], [40, 0]]}\n";

std::vector<Case> cases() {
  const std::string learn = "$B/homeward-replay learn --dataset kitti:data ";
  return {
      // The numbered cases.
      {"full_disk", nullptr,
       "trap '' XFSZ; ulimit -f 2; " + learn + "--trajectory previous.tum --force --map map",
       "could not be stored whole"},
      {"trajectory_is_a_directory", nullptr, learn + "--trajectory report --map map",
       "is a directory; a file to write is expected"},
      {"trajectory_exists", nullptr, learn + "--trajectory previous.tum --map map",
       "exists (an earlier run's?); give --force"},
      {"render_bench_into_a_dataset", nullptr, "$B/homeward-render-bench --frames 2 --kitti data",
       "not empty"},
      {"render_bench_onto_a_file", nullptr,
       "$B/homeward-render-bench --frames 2 --kitti previous.tum", "previous.tum"},
      {"render_bench_no_frames", nullptr, "$B/homeward-render-bench --frames 0", "--frames"},
      {"plot_over_a_report",
       [](const Sandbox& b) {
         b.write("control.ulg", test::craft_ulog({{'F', "control_cycle:uint64_t timestamp;"},
                                                  {'A', test::subscription(1, "control_cycle")}}));
       },
       "$B/homeward-log plot control.ulg --out report", "already holds cross_track.png"},
      {"nan_wind",
       [](const Sandbox& b) {
         b.write("s.yaml", "name: x\nwind: {mean_mps: [.nan, 0, 0]}\n" + kRoute);
       },
       "$B/homeward-mission --scenario s.yaml --out out", "wind.mean_mps"},
      {"infinite_waypoint",
       [](const Sandbox& b) {
         b.write("s.yaml", "name: x\nroute: {altitude_m: 12, waypoints: [[0, 0], [.inf, 0]]}\n");
       },
       "$B/homeward-mission --scenario s.yaml --out out", "route.waypoints"},
      {"nan_sun_azimuth",
       [](const Sandbox& b) {
         b.write("s.yaml", "name: x\nlighting: {learn: {sun_azimuth_deg: .nan}}\n" + kRoute);
       },
       "$B/homeward-mission --scenario s.yaml --out out", "sun_azimuth_deg"},
      {"fault_after_the_end",
       [](const Sandbox& b) {
         b.write("s.yaml",
                 "name: x\ntimeout_s: 100\nfaults: [{type: gps_jump, at_s: 5000}]\n" + kRoute);
       },
       "$B/homeward-mission --scenario s.yaml --out out", "past the mission's end"},
      {"control_check_missing_config", nullptr, "$B/homeward-control --check --config no-such.yaml",
       "no-such.yaml"},
      {"gcs_key_is_a_fifo", [](const Sandbox& b) { fifo(b, "key"); },
       "$B/homeward-gcs --key key status", "not a regular file"},
      {"control_key_is_a_fifo", [](const Sandbox& b) { fifo(b, "key"); },
       "$B/homeward-control --config " HOMEWARD_CONFIG_DIR "/control.yaml --ground-key key",
       "not a regular file"},
      {"gcs_key_links_to_dev_zero",
       [](const Sandbox& b) { fs::create_symlink("/dev/zero", b.dir() / "key"); },
       "$B/homeward-gcs --key key status", "not a regular file"},
      {"ulog_array_of_two_billion",
       [](const Sandbox& b) {
         b.write("big.ulg",
                 test::craft_ulog({{'F', "big:uint64_t timestamp;float[2000000000] x;"}}));
       },
       "$B/homeward-log info big.ulg", "big.ulg"},
      {"ulog_missing", nullptr, "$B/homeward-log info no-such.ulg", "no-such.ulg"},
      // Beyond the list, of the same kinds.
      {"waypoint_nan",
       [](const Sandbox& b) {
         b.write("route.waypoints",
                 "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t50.27\t-111.17\t0\t1\n"
                 "1 0 3 16 0 0 0 0 nan -111.17 30 1\n");
       },
       "$B/homeward-gcs --key previous.tum upload route.waypoints",
       "field 9 (latitude) 'nan' is not a finite number"},
      {"waypoint_altitude_1e30",
       [](const Sandbox& b) {
         b.write("route.waypoints", "QGC WPL 110\n1 0 3 16 0 0 0 0 50.27 -111.17 1e30 1\n");
       },
       "$B/homeward-gcs --key previous.tum upload route.waypoints", "relative to home is outside"},
      {"config_is_a_directory", nullptr, "$B/homeward-control --config report",
       "not a regular file"},
      {"config_key_twice",
       [](const Sandbox& b) { b.write("c.yaml", "rt:\n  rate_hz: 50\n  rate_hz: 5000\n"); },
       "$B/homeward-control --config c.yaml", "rate_hz"},
      {"return_speed_negative", nullptr,
       "$B/homeward-control --config " HOMEWARD_CONFIG_DIR "/control.yaml --return-speed -5",
       "follower.speed_mps"},
      {"camera_bad_source", nullptr, "$B/homeward-camera --source kitti:no-such-dataset",
       "no-such-dataset"},
      {"perception_map_is_a_file", nullptr, "$B/homeward-perception --map previous.tum",
       "not a directory"},
      {"euroc_rate_in_words",
       [](const Sandbox& b) {
         for (const char* cam : {"cam0", "cam1"}) {
           b.write(std::string("euroc/mav0/") + cam + "/sensor.yaml",
                   "T_BS:\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\nrate_hz: twenty\n"
                   "resolution: [128, 96]\nintrinsics: [100, 100, 64, 48]\n"
                   "distortion_coefficients: [0, 0, 0, 0]\n");
           b.write(std::string("euroc/mav0/") + cam + "/data.csv", "#timestamp,filename\n");
         }
       },
       "$B/homeward-replay learn --dataset euroc:euroc --trajectory t.tum",
       "rate_hz 'twenty' is not a number"},
      {"one_pixel_images",
       [](const Sandbox& b) {
         for (const char* eye : {"data/image_0/", "data/image_1/"}) {
           for (int i = 0; i < 4; ++i) {
             char file[16];
             std::snprintf(file, sizeof(file), "%06d.png", i);
             cv::imwrite((b.dir() / (std::string(eye) + file)).string(),
                         cv::Mat(1, 1, CV_8UC1, cv::Scalar(9)));
           }
         }
       },
       learn + "--trajectory t.tum", "1x1 is smaller than"},
      {"map_segment_is_a_fifo",
       [](const Sandbox& b) {
         fs::create_directories(b.dir() / "map");
         fifo(b, "map/graph-0000.log");
       },
       "$B/homeward-replay return --dataset kitti:data --map map --out loc.csv",
       "graph-0000.log is not a regular file"},
      {"append_to_nothing", nullptr, learn + "--trajectory t.tum --map report --append",
       "--append needs a map there"},
  };
}

TEST(BadInputSuite, EveryCaseIsRefusedClearlyInTimeLeavingEveryFileAsItWas) {
  std::size_t n = 0;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    expect_refused_cleanly(c);
    ++n;
  }
  std::printf("%zu hostile inputs, each refused within %d s and %llu GiB of address space\n", n,
              kTimeout_s, static_cast<unsigned long long>(kAddressSpace >> 30));
}

}  // namespace
}  // namespace homeward
