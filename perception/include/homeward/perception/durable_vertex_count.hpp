#pragma once
// How many of the map's vertices are durable (on the disk, fdatasync returned): the loaded ones,
// and each stored one once the store's writer thread reports its record durable. Control and
// the ground station are told this count beside the map's size, so that a map that stopped
// reaching the disk in flight is said once, with what of it would survive a power cut.
// on_durable runs on the store's writer thread; the rest on the frame thread.

#include <cstdint>
#include <deque>
#include <mutex>

#include "homeward/perception/map_store.hpp"
#include "homeward/perception/pose_graph.hpp"

namespace homeward::perception {

class DurableVertexCount {
 public:
  /// The store made its segment durable this far (MapStore's on_durable).
  void on_durable(const MapDurability& d) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (d.segment > durable_.segment ||
        (d.segment == durable_.segment && d.bytes > durable_.bytes)) {
      durable_ = d;
    }
    any_durable_ = true;
  }
  /// A vertex record was written (into the page cache) here.
  void on_stored(const RecordLocation& at) { pending_.push_back(at); }
  /// Vertices read from the disk: durable already.
  void add_loaded(uint64_t n) { count_ += n; }
  /// A new map: nothing of it is durable yet.
  void reset() {
    pending_.clear();
    count_ = 0;
  }
  /// The durable vertices now: the pending records the last report covers are counted.
  uint64_t count() {
    MapDurability d;
    bool any = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      d = durable_;
      any = any_durable_;
    }
    // A record is durable once its segment is behind the reported one, or it ends before the
    // reported bytes of the same segment (records are written in order).
    while (any && !pending_.empty() &&
           (pending_.front().segment < d.segment ||
            (pending_.front().segment == d.segment && pending_.front().offset < d.bytes))) {
      pending_.pop_front();
      ++count_;
    }
    return count_;
  }

 private:
  std::mutex mutex_;
  MapDurability durable_;
  bool any_durable_ = false;
  std::deque<RecordLocation> pending_;
  uint64_t count_ = 0;
};

}  // namespace homeward::perception
