// The map through a crash at any moment of a learn: homeward-replay learn (PerceptionCore, the
// learn pipeline homeward-perception runs, with its map store) is killed at random moments over
// the shared KITTI sequence. The store's writer thread reports each flush in the durable log the
// instant fdatasync returns.
//
// - A process crash (kill -9): the page cache outlives the process, so this checks that a
//   process dying mid-write leaves a map that reloads, every vertex with its landmarks and at
//   most a torn last record; it cannot tell whether anything was made durable.
// - A power cut: the same kills with a witness preloaded (power_cut_shim.cpp) that logs the size
//   each fdatasync covered; the files are then cut back to it, as a disk that lost power holds
//   them at worst. Every record the store reported durable must still be there: without the
//   writer's fdatasync (checked once by hand, removing it) this fails.
//
// HOMEWARD_KILLS sets the number of kills of each (5 in the suite; the figure is 50:
// HOMEWARD_KILLS=50 build/bin/test_replay_return --gtest_filter='MapCrash*').

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>

#include "../drivers/shared_data.hpp"
#include "homeward/perception/map_store.hpp"

namespace homeward::perception {
namespace {

namespace fs = std::filesystem;

// Starts homeward-replay learn into dir; returns its pid. With power_cut, the witness is
// preloaded and logs to dir/synced.log.
pid_t start_learn(const std::string& dir, bool power_cut = false) {
  const std::string bin = HOMEWARD_REPLAY_BIN;
  const std::string dataset = "kitti:" + test::kitti_seq1_dir();
  const std::string trajectory = dir + "/t.tum";
  const std::string map = dir + "/map";
  const std::string log = dir + "/durable.log";
  const std::string synced = dir + "/synced.log";
  const pid_t pid = fork();
  if (pid == 0) {
    if (power_cut) {
      ::setenv("LD_PRELOAD", HOMEWARD_POWER_CUT_SHIM, 1);
      ::setenv("HOMEWARD_POWER_CUT_LOG", synced.c_str(), 1);
    }
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(bin.c_str(), bin.c_str(), "learn", "--dataset", dataset.c_str(), "--trajectory",
            trajectory.c_str(), "--map", map.c_str(), "--durable-log", log.c_str(), nullptr);
    ::_exit(127);
  }
  return pid;
}

// The last durable report of each segment.
std::map<uint32_t, MapDurability> read_durable_log(const std::string& path) {
  std::map<uint32_t, MapDurability> out;
  std::ifstream in(path);
  MapDurability d;
  while (in >> d.segment >> d.records >> d.bytes) {
    out[d.segment] = d;
  }
  return out;
}

// The power goes: every file of dir loses what no fdatasync or fsync covered (the witness's log).
void cut_power(const std::string& dir) {
  std::map<std::string, long long> synced;
  std::ifstream in(dir + "/synced.log");
  std::string path;
  long long size = 0;
  while (in >> path >> size) {
    synced[path] = std::max(synced[path], size);
  }
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || name.rfind("graph-", 0) != 0) {
      continue;
    }
    const auto it = synced.find(fs::canonical(e.path()).string());
    fs::resize_file(e.path(), it != synced.end() ? static_cast<uintmax_t>(it->second) : 0);
  }
}

void kill_at_random_moments(bool power_cut) {
  if (!test::have_kitti_seq1()) {
    GTEST_SKIP() << "skipped: no shared data at " << test::kitti_seq1_dir();
  }
  const char* env = std::getenv("HOMEWARD_KILLS");
  const int kills = env != nullptr ? std::atoi(env) : 5;
  const std::string root = ::testing::TempDir() + "homeward_crash_" + std::to_string(getpid());
  fs::remove_all(root);
  // A whole run first: how long a learn takes here, so that the kills spread over all of it.
  fs::create_directories(root + "/full");
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t full = start_learn(root + "/full");
  int status = 0;
  ASSERT_EQ(waitpid(full, &status, 0), full);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the uninterrupted learn failed";
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto full_durable = read_durable_log(root + "/full/durable.log");
  ASSERT_EQ(full_durable.size(), 1u);
  const uint64_t full_records = full_durable.begin()->second.records;

  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> moment(0.0, run_s);
  int reloads = 0;
  uint64_t durable_total = 0;
  uint64_t lost = 0;
  for (int k = 0; k < kills; ++k) {
    const std::string dir = root + "/kill" + std::to_string(k);
    fs::create_directories(dir);
    const double at_s = moment(rng);
    const pid_t pid = start_learn(dir, power_cut);
    std::this_thread::sleep_for(std::chrono::duration<double>(at_s));
    ::kill(pid, SIGKILL);
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    if (power_cut && WIFSIGNALED(status)) {
      cut_power(dir);  // (a run that had finished closed its map: every record synced)
    }
    const auto durable = read_durable_log(dir + "/durable.log");
    // A run that did not finish leaves its map under the temporary name it writes a new map
    // under (it is put in place as --map only on success), with every durable record in it.
    const std::string partial = dir + "/map.partial-" + std::to_string(pid);
    const std::string map = fs::exists(partial) ? partial : dir + "/map";
    PoseGraph graph;
    const MapLoadReport report = MapStore::load(map, graph, true);
    for (const auto& [segment, d] : durable) {
      const auto it = report.records_by_segment.find(segment);
      const std::size_t loaded = it == report.records_by_segment.end() ? 0 : it->second;
      durable_total += d.records;
      lost += loaded < d.records ? d.records - loaded : 0;
      EXPECT_GE(loaded, d.records) << "kill " << k << " at " << at_s << " s: segment " << segment
                                   << " reported " << d.records << " records durable";
    }
    // Whatever was on disk reloads: at most a torn last record, every vertex with its landmarks.
    EXPECT_TRUE(report.problems.empty() || (report.torn_tail && report.problems.size() == 1))
        << "kill " << k << ": " << report.problems.front();
    bool whole = report.vertices == graph.vertex_count();
    for (const auto& [id, v] : graph.vertices()) {
      whole = whole && v.landmarks && v.landmarks->size() == v.landmark_count;
    }
    EXPECT_TRUE(whole) << "kill " << k;
    reloads += whole ? 1 : 0;
    fs::remove_all(dir);
  }
  std::printf(
      "%d %s over a %.1f s learn (%llu records when whole): %llu records reported "
      "durable, %llu of them lost; %d of %d maps reloaded\n",
      kills, power_cut ? "power cuts" : "kills", run_s,
      static_cast<unsigned long long>(full_records), static_cast<unsigned long long>(durable_total),
      static_cast<unsigned long long>(lost), reloads, kills);
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(reloads, kills);
  fs::remove_all(root);
}

TEST(MapCrash, AProcessKilledAtRandomMomentsLeavesAMapThatReloads) {
  kill_at_random_moments(false);
}

TEST(MapCrash, EveryRecordReportedDurableSurvivesAPowerCutAtRandomMoments) {
  kill_at_random_moments(true);
}

}  // namespace
}  // namespace homeward::perception
