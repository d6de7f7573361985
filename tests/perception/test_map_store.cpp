// The map on disk: round trip, corruption reported with its path and never written over, a
// torn record from a crash, a writer killed in the middle of a write, a full disk, and the
// memory manager's eviction and reload.

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <vector>

#include "homeward/perception/map_store.hpp"
#include "map_fixtures.hpp"

namespace homeward::perception {
namespace {

namespace fs = std::filesystem;
using map_fixtures::fresh_dir;
using map_fixtures::landmarks;
using map_fixtures::write_chain;

TEST(MapStore, RoundTripsVerticesLandmarksAndEdges) {
  const std::string dir = fresh_dir("roundtrip");
  write_chain(dir, 5);
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  EXPECT_TRUE(report.problems.empty());
  EXPECT_EQ(report.vertices, 5u);
  EXPECT_EQ(report.edges, 4u);
  const auto& v3 = g.vertex(3);
  ASSERT_TRUE(v3.landmarks);
  const auto expected = landmarks(23, 3);
  ASSERT_EQ(v3.landmarks->size(), expected.size());
  EXPECT_TRUE(v3.landmarks->points[7].isApprox(expected.points[7]));
  EXPECT_EQ(cv::norm(v3.landmarks->descriptors, expected.descriptors, cv::NORM_HAMMING), 0.0);
  EXPECT_NEAR(v3.T_sensor_vehicle.log()(4), 0.2, 1e-12);
  EXPECT_EQ(*g.next_privileged(2), 3u);
  EXPECT_EQ(*g.previous_privileged(2), 1u);
  EXPECT_EQ(g.window(2, 1, 2), (std::vector<uint64_t>{1, 2, 3, 4}));
  EXPECT_NEAR(g.chain_transform(4, 0)->r().x(), -4.0, 1e-12);
  EXPECT_NEAR(g.chain_transform(0, 4)->r().x(), 4.0, 1e-12);
}

// The frame thread only writes; the store's writer thread flushes and says how far the disk
// has it, in order, up to every record once sync() returns.
TEST(MapStore, TheWriterThreadReportsEveryRecordDurableInOrder) {
  const std::string dir = fresh_dir("durable");
  std::vector<MapDurability> reports;
  std::mutex m;
  uint64_t written = 0;
  {
    MapStore store(dir, [&](const MapDurability& d) {
      std::lock_guard<std::mutex> lock(m);
      reports.push_back(d);
    });
    for (int i = 0; i < 20; ++i) {
      Vertex v;
      v.id = static_cast<uint64_t>(i);
      store.append_vertex(v, landmarks(30, i));
    }
    store.sync();
    written = store.bytes_written();
    EXPECT_EQ(store.durability().records, 20u);
    EXPECT_EQ(store.durability().bytes, written);
  }
  ASSERT_FALSE(reports.empty());
  for (std::size_t i = 1; i < reports.size(); ++i) {
    EXPECT_GT(reports[i].records, reports[i - 1].records);
    EXPECT_GT(reports[i].bytes, reports[i - 1].bytes);
  }
  EXPECT_EQ(reports.back().records, 20u);
  EXPECT_EQ(reports.back().bytes, written);
  EXPECT_EQ(reports.back().segment, 0u);
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  ASSERT_EQ(report.records_by_segment.size(), 1u);
  EXPECT_EQ(report.records_by_segment.at(0), 20u);
}

// A record can pass its CRC and still be impossible (a writer's bug, memory corrupted before
// the checksum was taken): it is reported with its path and offset and skipped, never loaded.
TEST(MapStore, ARecordWithImpossibleContentIsReportedAndSkipped) {
  const std::string dir = fresh_dir("impossible");
  {
    MapStore store(dir);
    for (int i = 0; i < 3; ++i) {
      Vertex v;
      v.id = static_cast<uint64_t>(i);
      StereoLandmarks lm = landmarks(10, i);
      if (i == 1) {
        lm.points[4].y() = std::numeric_limits<double>::quiet_NaN();
      }
      store.append_vertex(v, lm);
    }
    Edge e;
    e.from = 0;
    e.to = 2;
    e.covariance(3, 3) = std::numeric_limits<double>::infinity();
    store.append_edge(e);
  }
  PoseGraph g;
  const auto report = MapStore::load(dir, g, false);
  EXPECT_EQ(report.vertices, 2u);
  EXPECT_FALSE(g.has_vertex(1));
  EXPECT_EQ(g.edge_count(), 0u);
  ASSERT_EQ(report.problems.size(), 2u);
  EXPECT_NE(report.problems[0].find("graph-0000.log at byte "), std::string::npos);
  EXPECT_NE(report.problems[0].find("vertex 1: landmark 4 has a non-finite number"),
            std::string::npos)
      << report.problems[0];
  EXPECT_NE(report.problems[1].find("edge 0 -> 2 is invalid"), std::string::npos)
      << report.problems[1];
}

TEST(MapStore, ACorruptRecordIsReportedWithItsPathAndLeftUntouched) {
  const std::string dir = fresh_dir("corrupt");
  write_chain(dir, 4);
  const std::string seg = MapStore::segment_name(dir, 0);
  // Flip a byte inside the second record's payload.
  std::fstream f(seg, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(2000);
  char c = 0;
  f.seekg(2000);
  f.get(c);
  f.seekp(2000);
  f.put(static_cast<char>(c ^ 0x5A));
  f.close();
  const auto before = fs::file_size(seg);
  std::ifstream a(seg, std::ios::binary);
  const std::string bytes_before((std::istreambuf_iterator<char>(a)), {});
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  // The bad record, then the edges that joined the vertex it held.
  ASSERT_GE(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find(seg), std::string::npos) << report.problems[0];
  EXPECT_NE(report.problems[0].find("checksum"), std::string::npos) << report.problems[0];
  EXPECT_LT(report.vertices, 4u);
  EXPECT_GE(report.vertices, 2u) << "the records after the bad one still load";
  std::ifstream b(seg, std::ios::binary);
  const std::string bytes_after((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(fs::file_size(seg), before);
  EXPECT_EQ(bytes_after, bytes_before) << "loading never writes";
}

TEST(MapStore, ADamagedHeaderIsScannedPastToTheNextWholeRecord) {
  const std::string dir = fresh_dir("header");
  write_chain(dir, 4);
  const std::string seg = MapStore::segment_name(dir, 0);
  // Overwrite the first record's marker: its framing is lost, not the records after it.
  std::fstream(seg, std::ios::in | std::ios::out | std::ios::binary).write("XXXX", 4);
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  ASSERT_FALSE(report.problems.empty());
  EXPECT_NE(report.problems[0].find("no record marker"), std::string::npos) << report.problems[0];
  EXPECT_NE(report.problems[0].find("loading resumes at byte"), std::string::npos);
  EXPECT_EQ(report.vertices, 3u) << "every record after the damaged header";
}

// The scan past damage reads fixed windows (a long route's damaged segment is hundreds of MB):
// a record whose marker straddles a window's edge is still found.
TEST(MapStore, TheScanFindsARecordAcrossItsReadWindowsEdge) {
  const std::string dir = fresh_dir("window");
  write_chain(dir, 2);
  const std::string seg = MapStore::segment_name(dir, 0);
  std::string bytes;
  {
    std::ifstream in(seg, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Damage the first record's marker and put noise before the second record (vertex 1): the
  // scan starts one byte past the damaged header, and its first window (1 MiB) ends two bytes
  // into vertex 1's marker.
  const std::size_t second = bytes.find("HWM1", 4);
  ASSERT_NE(second, std::string::npos);
  bytes.replace(0, 4, "XXXX");
  const std::string noise((1u << 20) - 1 - second, static_cast<char>(0xAB));
  const std::string damaged = bytes.substr(0, second) + noise + bytes.substr(second);
  {
    std::ofstream out(seg, std::ios::binary | std::ios::trunc);
    out.write(damaged.data(), static_cast<std::streamsize>(damaged.size()));
  }
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  ASSERT_FALSE(report.problems.empty());
  EXPECT_EQ(report.vertices, 1u) << "vertex 1, whose marker straddles the window's edge";
}

TEST(MapStore, AMissingSegmentIsReportedAndTheNextLoaded) {
  const std::string dir = fresh_dir("missing");
  write_chain(dir, 2);  // segment 0
  write_chain(dir, 2);  // segment 1 (the same ids again: a second writer)
  { MapStore third(dir); }
  fs::remove(MapStore::segment_name(dir, 1));
  PoseGraph g;
  const auto report = MapStore::load(dir, g, false);
  ASSERT_EQ(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find("graph-0001.log is missing"), std::string::npos);
  EXPECT_EQ(report.segments, 2u);
  // A new writer never takes the missing segment's number.
  MapStore next(dir);
  EXPECT_EQ(next.segment_path(), MapStore::segment_name(dir, 3));
}

TEST(MapStore, ATornLastRecordLeavesTheRestLoadable) {
  const std::string dir = fresh_dir("torn");
  write_chain(dir, 3);
  const std::string seg = MapStore::segment_name(dir, 0);
  fs::resize_file(seg, fs::file_size(seg) - 7);
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  EXPECT_TRUE(report.torn_tail);
  EXPECT_EQ(report.vertices, 3u);
  EXPECT_EQ(report.edges, 1u) << "the last edge was the torn record";
  // A new writer never appends to the damaged segment: it opens the next one.
  MapStore again(dir);
  EXPECT_EQ(again.segment_path(), MapStore::segment_name(dir, 1));
}

TEST(MapStore, AWriterKilledMidWriteLeavesALoadableMap) {
  const std::string dir = fresh_dir("killed");
  const pid_t child = fork();
  if (child == 0) {
    MapStore store(dir);
    for (uint64_t i = 0;; ++i) {
      Vertex v;
      v.id = i;
      store.append_vertex(v, landmarks(400, static_cast<int>(i)));
    }
  }
  usleep(300000);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  EXPECT_GT(report.vertices, 0u);
  EXPECT_LE(report.problems.size(), 1u) << "at most the record being written when killed";
  for (const auto& [id, v] : g.vertices()) {
    ASSERT_TRUE(v.landmarks);
    EXPECT_EQ(v.landmarks->size(), 400u);
  }
}

TEST(MapStore, AFullDiskFailsClearlyAndKeepsWholeRecords) {
  // A file-size limit stands in for a full disk: writes past it fail (EFBIG) as they would with
  // ENOSPC, in a child process so that the limit stays there.
  const std::string dir = fresh_dir("full");
  int pipe_fd[2];
  ASSERT_EQ(pipe(pipe_fd), 0);
  const pid_t child = fork();
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);
    rlimit limit{20000, 20000};
    setrlimit(RLIMIT_FSIZE, &limit);
    MapStore store(dir);
    int written = 0;
    try {
      for (uint64_t i = 0; i < 100; ++i) {
        Vertex v;
        v.id = i;
        store.append_vertex(v, landmarks(60, static_cast<int>(i)));
        ++written;
      }
    } catch (const std::runtime_error& e) {
      const std::string message = std::to_string(written) + " " + e.what();
      [[maybe_unused]] auto n = write(pipe_fd[1], message.data(), message.size());
    }
    _exit(0);
  }
  close(pipe_fd[1]);
  char buf[512] = {};
  [[maybe_unused]] auto n = read(pipe_fd[0], buf, sizeof(buf) - 1);
  close(pipe_fd[0]);
  int status = 0;
  waitpid(child, &status, 0);
  const std::string message(buf);
  const int written = std::atoi(buf);
  EXPECT_GT(written, 0);
  EXPECT_NE(message.find(MapStore::segment_name(dir, 0)), std::string::npos) << message;
  PoseGraph g;
  const auto report = MapStore::load(dir, g, true);
  EXPECT_TRUE(report.problems.empty()) << report.problems.front();
  EXPECT_EQ(report.vertices, static_cast<std::size_t>(written)) << "every acknowledged record";
}

TEST(MemoryManager, EvictsAndReloadsLandmarks) {
  const std::string dir = fresh_dir("memory");
  write_chain(dir, 10);
  PoseGraph g;
  MapStore::load(dir, g, false);
  EXPECT_EQ(g.resident_landmark_vertices(), 0u);
  MemoryManager mm(g, dir);
  EXPECT_EQ(mm.keep_only({3, 4, 5}), 3u);
  EXPECT_EQ(g.resident_landmark_vertices(), 3u);
  EXPECT_EQ(g.vertex(4).landmarks->size(), 24u);
  EXPECT_EQ(mm.keep_only({5, 6}), 1u);
  EXPECT_EQ(g.resident_landmark_vertices(), 2u);
  EXPECT_FALSE(g.vertex(3).landmarks);
}

// Eviction only of what the store reports durable: after a failed fdatasync the RAM copy may
// be the only one.
TEST(MemoryManager, KeepsLandmarksWhoseRecordsAreNotYetDurable) {
  const std::string dir = fresh_dir("durable");
  write_chain(dir, 6);
  PoseGraph g;
  MapStore::load(dir, g, true);
  MemoryManager mm(g, dir);
  mm.keep_only({0, 1, 2, 3, 4, 5});
  // The store has made its segment durable up to vertex 3's record (not including it).
  MapDurability durable;
  durable.segment = 0;
  durable.bytes = g.vertex(3).location.offset;
  mm.keep_only({5}, &durable);
  EXPECT_FALSE(g.vertex(0).landmarks) << "durable: evicted";
  EXPECT_FALSE(g.vertex(2).landmarks);
  EXPECT_TRUE(g.vertex(3).landmarks) << "not yet durable: kept";
  EXPECT_TRUE(g.vertex(4).landmarks);
  durable.bytes = ~0ull;
  mm.keep_only({5}, &durable);
  EXPECT_FALSE(g.vertex(3).landmarks) << "durable now";
}

}  // namespace
}  // namespace homeward::perception
