#include "homeward/perception/return_memory.hpp"

#include <algorithm>

#include "homeward/perception/map_store.hpp"

namespace homeward::perception {

std::vector<uint64_t> prefetch_order(const PoseGraph& graph, uint64_t trunk, bool towards_start,
                                     int ahead, int behind) {
  // window() lists in route order; before_ids ends with the trunk, after_ids starts with it.
  const auto before_ids = graph.window(trunk, towards_start ? ahead : behind, 0);
  const auto after_ids = graph.window(trunk, 0, towards_start ? behind : ahead);
  const std::vector<uint64_t> back(before_ids.rbegin(), before_ids.rend());
  const std::vector<uint64_t>& fwd = after_ids;
  const std::vector<uint64_t>& ahead_ids = towards_start ? back : fwd;
  const std::vector<uint64_t>& behind_ids = towards_start ? fwd : back;
  std::vector<uint64_t> order{trunk};
  for (std::size_t k = 1; k < std::max(ahead_ids.size(), behind_ids.size()); ++k) {
    if (k < ahead_ids.size()) {
      order.push_back(ahead_ids[k]);
    }
    if (k < behind_ids.size()) {
      order.push_back(behind_ids[k]);
    }
  }
  return order;
}

ReturnMemory::ReturnMemory(PoseGraph& graph, std::string map_dir, bool background)
    : graph_(graph), dir_(std::move(map_dir)) {
  for (const auto& [id, v] : graph.vertices()) {
    Vertex& vertex = graph.vertex(id);
    if (vertex.landmarks) {
      cache_[id] = std::move(vertex.landmarks);
      vertex.landmarks.reset();
      if (!vertex.location.valid) {
        pinned_.insert(id);
      }
    }
  }
  stats_.resident = cache_.size();
  if (background) {
    thread_ = std::thread([this] { loader(); });
  }
}

ReturnMemory::~ReturnMemory() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
}

void ReturnMemory::want(std::vector<uint64_t> ids) {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::set<uint64_t> keep(ids.begin(), ids.end());
  for (auto it = cache_.begin(); it != cache_.end();) {
    if (keep.count(it->first) == 0 && pinned_.count(it->first) == 0) {
      it = cache_.erase(it);
      ++stats_.evictions;
    } else {
      ++it;
    }
  }
  stats_.resident = cache_.size();
  wanted_ = std::move(ids);
  ++generation_;
  if (thread_.joinable()) {
    lock.unlock();
    wake_.notify_one();
  } else {
    load_wanted(lock);
  }
}

void ReturnMemory::load_wanted(std::unique_lock<std::mutex>& lock) {
  const uint64_t generation = generation_;
  const std::vector<uint64_t> wanted = wanted_;
  for (uint64_t id : wanted) {
    if (stop_ || generation != generation_) {
      return;  // a newer wish list: start again from its most urgent vertex
    }
    if (cache_.count(id) != 0 || unreadable_.count(id) != 0 || !graph_.has_vertex(id)) {
      continue;
    }
    const RecordLocation where = graph_.vertex(id).location;
    if (!where.valid) {
      continue;
    }
    lock.unlock();
    auto landmarks = read(id, where);
    lock.lock();
    if (landmarks && std::find(wanted_.begin(), wanted_.end(), id) != wanted_.end()) {
      cache_[id] = std::move(landmarks);
      ++stats_.loads;
      stats_.resident = cache_.size();
    }
  }
  done_generation_ = generation;
  idle_.notify_all();
}

void ReturnMemory::loader() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait(lock, [&] { return stop_ || done_generation_ != generation_; });
    if (!stop_) {
      load_wanted(lock);
    }
  }
}

std::shared_ptr<const StereoLandmarks> ReturnMemory::read(uint64_t id,
                                                          const RecordLocation& where) {
  try {
    return MapStore::load_landmarks(dir_, where);
  } catch (const std::exception& e) {
    // Reported once with its path and offset, never retried and never rewritten: localization
    // goes on without this vertex.
    std::lock_guard<std::mutex> lock(mutex_);
    if (unreadable_.insert(id).second) {
      problems_.push_back("vertex " + std::to_string(id) + ": " + e.what());
    }
    return nullptr;
  }
}

std::shared_ptr<const StereoLandmarks> ReturnMemory::resident(uint64_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = cache_.find(id);
  return it == cache_.end() ? nullptr : it->second;
}

std::shared_ptr<const StereoLandmarks> ReturnMemory::read_now(uint64_t id) {
  if (auto cached = resident(id)) {
    return cached;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (unreadable_.count(id) != 0 || !graph_.has_vertex(id) || !graph_.vertex(id).location.valid) {
      return nullptr;
    }
  }
  return read(id, graph_.vertex(id).location);
}

void ReturnMemory::wait_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return stop_ || done_generation_ == generation_; });
}

bool ReturnMemory::all_resident(const std::vector<uint64_t>& ids) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (uint64_t id : ids) {
    if (cache_.count(id) == 0 && unreadable_.count(id) == 0 && graph_.has_vertex(id) &&
        graph_.vertex(id).location.valid) {
      return false;
    }
  }
  return true;
}

void ReturnMemory::count_miss() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.misses;
}

ReturnMemoryStats ReturnMemory::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::vector<std::string> ReturnMemory::problems() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return problems_;
}

}  // namespace homeward::perception
