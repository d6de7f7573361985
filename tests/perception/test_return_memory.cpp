// The return's memory manager and checkpoint: the vertices ahead of the trunk in the direction
// of travel are loaded before localization needs them (in the loader's thread), the ones behind
// are evicted, landmarks that were never stored are never dropped, an unreadable record is
// reported with its path and left as it is, and a restarted process finds where the return had
// got to (but not an earlier mission's).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "homeward/perception/map_localizer.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/return_checkpoint.hpp"
#include "homeward/perception/return_memory.hpp"
#include "map_fixtures.hpp"

namespace homeward::perception {
namespace {

namespace fs = std::filesystem;
using map_fixtures::fresh_dir;
using map_fixtures::write_chain;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(PrefetchOrder, TrunkFirstThenAheadBeforeBehindThenFurtherAhead) {
  const std::string dir = fresh_dir("prefetch_order");
  write_chain(dir, 30);
  PoseGraph g;
  MapStore::load(dir, g, false);
  // Flying home (towards vertex 0) from trunk 20: 4 ahead, 2 behind.
  EXPECT_EQ(prefetch_order(g, 20, true, 4, 2), (std::vector<uint64_t>{20, 19, 21, 18, 22, 17, 16}));
  // The other way along the route.
  EXPECT_EQ(prefetch_order(g, 20, false, 4, 2),
            (std::vector<uint64_t>{20, 21, 19, 22, 18, 23, 24}));
  // Near the start the window is cut short, not padded.
  EXPECT_EQ(prefetch_order(g, 1, true, 4, 1), (std::vector<uint64_t>{1, 0, 2}));
}

TEST(ReturnMemory, LoadsAheadInItsOwnThreadAndEvictsBehind) {
  const std::string dir = fresh_dir("return_memory");
  write_chain(dir, 40);
  PoseGraph g;
  MapStore::load(dir, g, false);
  ReturnMemory memory(g, dir, true);
  EXPECT_EQ(memory.stats().resident, 0u);
  // Walk the trunk home from 35 to 5, as the tracker does; after each step the loader has
  // what the next step's window needs.
  const MapLocalizer localizer(VoConfig{}, LocalizerConfig{});
  int missing = 0;
  for (uint64_t trunk = 35; trunk >= 5; --trunk) {
    memory.want(prefetch_order(g, trunk, true, 9, 4));
    memory.wait_idle();
    const auto map = localizer.migrate(
        g, trunk - 1, 3, 3, [&](uint64_t id) { return memory.resident(id); }, &missing);
    EXPECT_EQ(map.size(), static_cast<std::size_t>(7 * (20 + (trunk - 1)))) << trunk;
  }
  EXPECT_EQ(missing, 0) << "the window one step ahead was always resident";
  const auto stats = memory.stats();
  EXPECT_EQ(stats.resident, 10u) << "from the start to 4 behind trunk 5, nothing more";
  EXPECT_TRUE(memory.resident(0) != nullptr);  // 9 ahead of 5 reaches the start
  EXPECT_TRUE(memory.resident(9) != nullptr);
  EXPECT_TRUE(memory.resident(10) == nullptr) << "behind the trunk by more than the margin";
  EXPECT_EQ(stats.loads, 40u) << "every vertex read once";
  EXPECT_GT(stats.evictions, 0u);
  EXPECT_TRUE(memory.problems().empty());
}

TEST(ReturnMemory, NeverDropsLandmarksThatWereNotStored) {
  const std::string dir = fresh_dir("return_memory_pinned");
  write_chain(dir, 5);
  PoseGraph g;
  MapStore::load(dir, g, false);
  // A vertex learned while the disk was full: in memory only.
  Vertex v;
  v.id = 5;
  v.landmark_count = 21;
  v.landmarks = std::make_shared<const StereoLandmarks>(map_fixtures::landmarks(21, 5));
  g.add_vertex(v);
  ReturnMemory memory(g, dir, false);
  EXPECT_FALSE(g.vertex(5).landmarks) << "moved into the cache";
  memory.want({0, 1});
  ASSERT_TRUE(memory.resident(5) != nullptr);
  EXPECT_EQ(memory.resident(5)->size(), 21u);
  EXPECT_TRUE(memory.resident(0) != nullptr);
  memory.want({});
  EXPECT_TRUE(memory.resident(0) == nullptr);
  EXPECT_TRUE(memory.resident(5) != nullptr) << "its only copy";
}

TEST(ReturnMemory, AnUnreadableRecordIsReportedOnceAndLeftAsItIs) {
  const std::string dir = fresh_dir("return_memory_corrupt");
  write_chain(dir, 6);
  PoseGraph g;
  MapStore::load(dir, g, false);
  const std::string segment = MapStore::segment_name(dir, 0);
  // Flip a byte inside vertex 3's payload: its CRC no longer matches.
  const RecordLocation at = g.vertex(3).location;
  {
    std::fstream f(segment, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(at.offset + 12 + 40));
    f.put('\x5a');
  }
  const std::string before = read_all(segment);
  ReturnMemory memory(g, dir, true);
  memory.want({2, 3, 4});
  memory.wait_idle();
  memory.want({3, 4, 2});  // asked again: not read again
  memory.wait_idle();
  EXPECT_TRUE(memory.resident(2) != nullptr);
  EXPECT_TRUE(memory.resident(4) != nullptr);
  EXPECT_TRUE(memory.resident(3) == nullptr);
  EXPECT_TRUE(memory.read_now(3) == nullptr);
  const auto problems = memory.problems();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find(segment), std::string::npos) << problems[0];
  EXPECT_NE(problems[0].find("at byte " + std::to_string(at.offset)), std::string::npos)
      << problems[0];
  EXPECT_EQ(read_all(segment), before) << "the map is never written over";
}

TEST(ReturnMemory, ThePlacementSearchReadsWithoutGrowingTheCache) {
  const std::string dir = fresh_dir("return_memory_read_now");
  write_chain(dir, 10);
  PoseGraph g;
  MapStore::load(dir, g, false);
  ReturnMemory memory(g, dir, false);
  for (uint64_t id = 0; id < 10; ++id) {
    const auto lm = memory.read_now(id);
    ASSERT_TRUE(lm != nullptr);
    EXPECT_EQ(lm->size(), 20u + id);
  }
  EXPECT_EQ(memory.stats().resident, 0u);
}

TEST(ReturnCheckpoint, ARestartFindsWhereTheReturnHadGot) {
  const std::string dir = fresh_dir("checkpoint");
  write_chain(dir, 3);
  EXPECT_FALSE(read_return_checkpoint(dir)) << "none yet";
  ASSERT_TRUE(write_return_checkpoint(dir, 2));
  ASSERT_TRUE(write_return_checkpoint(dir, 1));
  EXPECT_EQ(read_return_checkpoint(dir), std::optional<uint64_t>(1));
  EXPECT_FALSE(fs::exists(dir + "/return-checkpoint.tmp"));
}

TEST(ReturnCheckpoint, AnEarlierMissionsCheckpointIsIgnored) {
  const std::string dir = fresh_dir("checkpoint_stale");
  write_chain(dir, 3);
  ASSERT_TRUE(write_return_checkpoint(dir, 2));
  // A new learn phase writes a new segment after it.
  fs::last_write_time(
      dir + "/return-checkpoint",
      fs::last_write_time(MapStore::segment_name(dir, 0)) - std::chrono::seconds(10));
  EXPECT_FALSE(read_return_checkpoint(dir));
}

TEST(ReturnCheckpoint, GarbageIsNoCheckpoint) {
  const std::string dir = fresh_dir("checkpoint_garbage");
  write_chain(dir, 3);
  std::ofstream(dir + "/return-checkpoint") << "not a checkpoint\n";
  EXPECT_FALSE(read_return_checkpoint(dir));
}

}  // namespace
}  // namespace homeward::perception
