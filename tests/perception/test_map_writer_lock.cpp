// One writer per map, and segment numbers with no ceiling the loader does not share: a second
// writer is refused naming the holder's pid (in this process or another), the lock goes with
// its holder however it ends, and a map past graph-9999.log loads every segment it has.

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "homeward/perception/durable_vertex_count.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/map_writer_lock.hpp"
#include "map_fixtures.hpp"

namespace homeward::perception {
namespace {

namespace fs = std::filesystem;
using map_fixtures::fresh_dir;
using map_fixtures::landmarks;
using map_fixtures::write_chain;

TEST(MapWriterLock, ASecondWriterIsRefusedNamingTheHolder) {
  const std::string dir = fresh_dir("lock_second");
  auto first = std::make_unique<MapWriterLock>(dir);
  try {
    MapWriterLock second(dir + "/");  // the same map, spelled with a trailing slash
    FAIL() << "two writers hold " << dir;
  } catch (const MapLockError& e) {
    EXPECT_TRUE(e.busy());
    EXPECT_EQ(e.holder(), getpid());
    EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(getpid())), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
  }
  first.reset();
  EXPECT_NO_THROW(MapWriterLock again(dir)) << "released with its holder";
}

TEST(MapWriterLock, LivesBesideTheMapSoThatMovingTheMapKeepsIt) {
  const std::string dir = fresh_dir("lock_beside");
  EXPECT_EQ(
      MapWriterLock::lock_path(dir),
      (fs::path(dir).parent_path() / ("." + fs::path(dir).filename().string() + ".lock")).string());
  EXPECT_EQ(MapWriterLock::lock_path(dir + "/"), MapWriterLock::lock_path(dir));
  EXPECT_EQ(MapWriterLock::lock_path(dir + "/./"), MapWriterLock::lock_path(dir));
  MapWriterLock lock(dir);
  write_chain(dir, 2);
  EXPECT_EQ(segment_numbers(dir), (std::vector<uint32_t>{0})) << "nothing of the lock in the map";
}

// Another process's lock, and the kernel's release of it when that process is killed.
TEST(MapWriterLock, AnotherProcessIsNamedAndItsLockEndsWithIt) {
  const std::string dir = fresh_dir("lock_child");
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  if (child == 0) {
    MapWriterLock lock(dir);
    [[maybe_unused]] auto n = write(ready[1], "k", 1);
    pause();
    _exit(0);
  }
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  try {
    MapWriterLock mine(dir);
    FAIL() << "a map locked by pid " << child << " was locked again";
  } catch (const MapLockError& e) {
    EXPECT_EQ(e.holder(), child) << e.what();
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_NO_THROW(MapWriterLock after(dir)) << "a killed holder's lock is gone with it";
}

TEST(MapWriterLock, ASymbolicLinkAtTheLocksNameIsRefusedNotFollowed) {
  const std::string dir = fresh_dir("lock_link");
  const std::string victim = dir + "-victim";
  std::ofstream(victim) << "precious";
  fs::create_symlink(victim, MapWriterLock::lock_path(dir));
  EXPECT_THROW(MapWriterLock lock(dir), MapLockError);
  std::ifstream in(victim);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "precious");
  fs::remove(MapWriterLock::lock_path(dir));
  fs::remove(victim);
}

// graph-9999.log's successor was graph-10000.log, which the loader (four digits) never read:
// what an append wrote there was lost on the next load.
TEST(MapStore, SegmentsPastTheFourDigitNamesAreWrittenAndLoaded) {
  const std::string dir = fresh_dir("segments_past_9999");
  write_chain(dir, 3);
  fs::rename(MapStore::segment_name(dir, 0), MapStore::segment_name(dir, 9999));
  {
    MapStore store(dir);
    EXPECT_EQ(fs::path(store.segment_path()).filename(), "graph-10000.log");
    Vertex v;
    v.id = 3;
    store.append_vertex(v, landmarks(10, 3));
  }
  {
    MapStore store(dir);
    EXPECT_EQ(fs::path(store.segment_path()).filename(), "graph-10001.log");
    Vertex v;
    v.id = 4;
    store.append_vertex(v, landmarks(10, 4));
  }
  EXPECT_EQ(segment_numbers(dir), (std::vector<uint32_t>{9999, 10000, 10001}));
  PoseGraph g;
  const auto report = MapStore::load(dir, g, false);
  EXPECT_EQ(report.vertices, 5u);
  EXPECT_EQ(report.segments, 3u);
  ASSERT_EQ(report.problems.size(), 1u) << "the missing 0 to 9998, in one line";
  EXPECT_NE(report.problems[0].find("(9999 segments) are missing"), std::string::npos)
      << report.problems[0];
  EXPECT_EQ(report.records_by_segment.at(10001), 1u);
}

// Names that are not segment_name's are not segments (no number has two files), and a segment
// that is not a regular file is reported and skipped: a FIFO would have blocked the load.
TEST(MapStore, OnlySegmentNamesAreSegmentsAndOnlyRegularFilesAreRead) {
  const std::string dir = fresh_dir("segment_names");
  write_chain(dir, 2);
  std::ofstream(dir + "/graph-00000.log") << "a second name for segment 0";
  std::ofstream(dir + "/graph-12a4.log") << "not a number";
  std::ofstream(dir + "/graph-99999999999.log") << "past uint32";
  fs::create_directory(MapStore::segment_name(dir, 1));
  ASSERT_EQ(mkfifo(MapStore::segment_name(dir, 2).c_str(), 0600), 0);
  EXPECT_EQ(segment_numbers(dir), (std::vector<uint32_t>{0, 1, 2}));
  PoseGraph g;
  const auto report = MapStore::load(dir, g, false);
  EXPECT_EQ(report.vertices, 2u);
  ASSERT_EQ(report.problems.size(), 2u);
  EXPECT_NE(report.problems[0].find("graph-0001.log is not a regular file"), std::string::npos);
  EXPECT_NE(report.problems[1].find("graph-0002.log is not a regular file"), std::string::npos);
}

// What control and the ground are told is on the disk: loaded vertices, and each stored one
// once the store reports its record durable, in its segment's order.
TEST(DurableVertexCount, CountsARecordOnlyOnceTheStoreReportsItDurable) {
  DurableVertexCount c;
  c.add_loaded(10);
  c.on_stored({3, 100, true});
  c.on_stored({3, 400, true});
  EXPECT_EQ(c.count(), 10u) << "nothing reported durable yet";
  c.on_durable({3, 2, 400});
  EXPECT_EQ(c.count(), 11u) << "the record at 400 ends after the durable 400 bytes";
  c.on_durable({3, 3, 900});
  EXPECT_EQ(c.count(), 12u);
  c.on_stored({4, 0, true});
  c.on_durable({3, 3, 800});  // an older report arriving late changes nothing
  EXPECT_EQ(c.count(), 12u);
  c.on_durable({4, 1, 300});
  EXPECT_EQ(c.count(), 13u);
  c.reset();
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace homeward::perception
