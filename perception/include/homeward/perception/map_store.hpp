#pragma once
// The map on disk: an append-only log of protobuf records (proto/map.proto), one segment file
// per writing session (MAPDIR/graph-0000.log, graph-0001.log, ..., graph-10000.log, ...).
// A record is
//   "HWM1" | u32 payload length | u32 CRC-32C of the payload | payload
// and is written on the caller's thread (into the page cache, which a killed process does not
// lose) and fdatasync'ed by the store's writer thread, so the frame thread never waits for the
// disk. A record counts as durable (survives a power cut) once the writer thread has reported
// it: a crash leaves every durable record whole and at most a torn last one, which loading
// detects by its length or CRC and reports. A new segment's directory entry is fsync'ed too.
// Loading scans forward past a damaged header to the next record marker whose record checks out,
// and a missing segment is reported and the next one loaded. Existing segments are never written
// again: a corrupt record is reported with its path and offset and left as it is. A write that
// fails (a full disk) is cut back, so the segment stays a sequence of whole records.
//
// The memory manager keeps only the landmarks that are wanted in RAM (learn: the newest
// vertices; return: a window around the trunk) and reloads the rest from their records.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "homeward/perception/pose_graph.hpp"

namespace homeward::perception {

uint32_t crc32c(const uint8_t* data, std::size_t n, uint32_t crc = 0);

/// fsync(2) on a directory, so that a file created or renamed in it survives a power cut
/// (the entry is in the directory, not only the file's data on disk). False on an error.
bool fsync_directory(const std::string& dir);
/// The segment numbers present in MAPDIR (graph-NNNN.log, graph-NNNNN.log past 9999), in order.
std::vector<uint32_t> segment_numbers(const std::string& dir);

struct MapLoadReport {
  std::size_t vertices = 0;
  std::size_t edges = 0;
  std::size_t segments = 0;
  bool torn_tail = false;             // a record cut short at the end of a segment (a crash)
  std::vector<std::string> problems;  // one line per bad record: path, offset, what is wrong
  std::map<uint32_t, std::size_t> records_by_segment;  // whole, checksummed records read
};

/// How much of a segment is on the disk (fdatasync returned): its first `records` records,
/// `bytes` bytes.
struct MapDurability {
  uint32_t segment = 0;
  uint64_t records = 0;
  uint64_t bytes = 0;
};

class MapStore {
 public:
  /// Opens MAPDIR for writing (creating it), in a new segment. Throws std::runtime_error.
  /// on_durable, if given, is called on the writer thread after each fdatasync that made more
  /// records durable (a crash test's witness; an operator's progress line).
  explicit MapStore(const std::string& dir,
                    std::function<void(const MapDurability&)> on_durable = {});
  /// Makes every record durable (waits for the writer thread), then closes the segment.
  ~MapStore();
  MapStore(const MapStore&) = delete;
  MapStore& operator=(const MapStore&) = delete;

  /// Appends the vertex with its landmarks; returns where its record is. Throws on I/O errors
  /// (the segment is cut back to its last whole record first), and once a flush has failed
  /// (no record after it could be made durable).
  RecordLocation append_vertex(const Vertex& vertex, const StereoLandmarks& landmarks);
  void append_edge(const Edge& edge);

  const std::string& dir() const { return dir_; }
  const std::string& segment_path() const { return path_; }
  uint64_t bytes_written() const { return offset_; }
  /// What the writer thread has made durable so far.
  MapDurability durability() const;
  /// Blocks until every record written so far is durable. Throws if a flush failed.
  void sync();

  /// Reads every segment of MAPDIR into graph (vertex landmarks only if keep_landmarks).
  /// Never throws for bad records: they are skipped and reported.
  static MapLoadReport load(const std::string& dir, PoseGraph& graph, bool keep_landmarks);
  /// The landmarks of the vertex record at location. Throws std::runtime_error naming the
  /// file and offset if the record is unreadable.
  static std::shared_ptr<const StereoLandmarks> load_landmarks(const std::string& dir,
                                                               const RecordLocation& location);
  static std::string segment_name(const std::string& dir, uint32_t segment);

 private:
  void append(const std::string& payload, uint64_t& record_offset);
  void flush_loop();
  std::string dir_;
  std::string path_;
  uint32_t segment_ = 0;
  int fd_ = -1;
  uint64_t offset_ = 0;  // the caller's thread's end of the segment
  // Shared with the writer thread.
  std::function<void(const MapDurability&)> on_durable_;
  mutable std::mutex mutex_;
  std::condition_variable written_cv_;  // more to flush, or stop
  std::condition_variable durable_cv_;  // more is durable, or a flush failed
  uint64_t written_bytes_ = 0;
  uint64_t written_records_ = 0;
  MapDurability durable_;
  std::string flush_error_;
  bool stop_ = false;
  std::thread writer_;
};

/// Keeps the landmarks of the wanted vertices in RAM, and only those (of the ones stored).
class MemoryManager {
 public:
  MemoryManager(PoseGraph& graph, std::string map_dir) : graph_(graph), dir_(std::move(map_dir)) {}
  /// Loads the wanted vertices' landmarks that are not resident; evicts every other vertex's
  /// that is safely on disk. Returns how many were loaded. A record that cannot be read back
  /// (corrupt, truncated, its file gone) is reported in problems() with its path and offset,
  /// and its vertex is left without landmarks: localization skips it rather than the process
  /// failing, and the file is never rewritten.
  /// O(wanted + resident) per call, not O(route): only the vertices it has made or kept
  /// resident are considered for eviction (a vertex added with its landmarks is taken over
  /// the first time it is wanted). durable: what the store writing the map has made durable
  /// (MapStore::durability()); a vertex whose record is not yet durable keeps its landmarks.
  /// Null: every stored record counts as durable (a map loaded from disk).
  std::size_t keep_only(const std::set<uint64_t>& wanted, const MapDurability* durable = nullptr);
  /// The graph was emptied (a new map): nothing of it is resident any more.
  void forget() {
    resident_.clear();
    problems_.clear();
  }
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  PoseGraph& graph_;
  std::string dir_;
  std::set<uint64_t> resident_;
  std::vector<std::string> problems_;
};

}  // namespace homeward::perception
