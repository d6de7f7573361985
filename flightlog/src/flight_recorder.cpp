#include "homeward/flightlog/flight_recorder.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "homeward/common/clock.hpp"
#include "homeward/flightlog/ulog_writer.hpp"

namespace homeward::flightlog {
namespace {

std::string file_for(const std::string& path_or_dir, const std::string& process) {
  if (path_or_dir.size() > 4 && path_or_dir.substr(path_or_dir.size() - 4) == ".ulg") {
    return path_or_dir;
  }
  std::filesystem::create_directories(path_or_dir);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", &utc);
  return (std::filesystem::path(path_or_dir) / (process + "-" + stamp + ".ulg")).string();
}

}  // namespace

FlightRecorder::FlightRecorder(const std::string& path_or_dir, const std::string& process,
                               const std::vector<Topic>& topics, uint64_t start_us)
    : path_(file_for(path_or_dir, process)),
      writer_(std::make_unique<UlogWriter>(path_, start_us)),
      ring_(std::make_unique<SpscRing<Slot, kRing>>()) {
  writer_->info("sys_name", "homeward");
  writer_->info("process", process);
  for (const Topic& t : topics) {
    writer_->format(t.name + ":" + t.fields);
  }
  for (std::size_t i = 0; i < topics.size(); ++i) {
    writer_->add_subscription(static_cast<uint16_t>(i), topics[i].name);
  }
  writer_->flush();
}

std::unique_ptr<FlightRecorder> FlightRecorder::start_in(const std::string& dir,
                                                         const std::string& process,
                                                         const std::vector<Topic>& topics) {
  if (dir.empty()) {
    return nullptr;
  }
  auto r = std::make_unique<FlightRecorder>(dir, process, topics,
                                            static_cast<uint64_t>(monotonic_now_ns() / 1000));
  r->start();
  return r;
}

FlightRecorder::~FlightRecorder() { stop(); }

void FlightRecorder::start() {
  if (running_.exchange(true)) {
    return;
  }
  thread_ = std::thread([this] { run(); });
}

void FlightRecorder::stop() {
  running_ = false;
  if (thread_.joinable()) {
    thread_.join();
  }
  if (writer_) {
    try {
      drain();
      writer_->flush();
    } catch (const std::exception&) {
      // The disk is full or gone: what is in the file stays readable up to there.
    }
    writer_.reset();
  }
}

bool FlightRecorder::record(uint16_t topic, const uint8_t* payload, std::size_t n) noexcept {
  Slot s;
  s.topic = topic;
  s.size = static_cast<uint16_t>(std::min(n, kMaxPayload));
  std::memcpy(s.bytes, payload, s.size);
  if (!ring_->try_push(s)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  return true;
}

bool FlightRecorder::text(char level, uint64_t timestamp_us, const char* message) noexcept {
  Slot s;
  s.topic = kTextTopic;
  s.level = level;
  s.timestamp_us = timestamp_us;
  s.size = static_cast<uint16_t>(strnlen(message, kMaxText));
  std::memcpy(s.bytes, message, s.size);
  if (!ring_->try_push(s)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  return true;
}

void FlightRecorder::drain() {
  Slot s;
  while (ring_->try_pop(s)) {
    if (s.topic == kTextTopic) {
      writer_->text(s.level, s.timestamp_us, std::string(reinterpret_cast<char*>(s.bytes), s.size));
      last_timestamp_us_ = std::max(last_timestamp_us_, s.timestamp_us);
    } else {
      writer_->data(s.topic, s.bytes, s.size);
      uint64_t t = 0;
      std::memcpy(&t, s.bytes, std::min<std::size_t>(8, s.size));
      last_timestamp_us_ = std::max(last_timestamp_us_, t);
    }
    written_.fetch_add(1, std::memory_order_relaxed);
  }
  // Drops since the last drain: marked where they happened (between what was written before
  // and what comes next), as PX4's logger marks its own.
  const uint64_t dropped = dropped_.load(std::memory_order_relaxed);
  if (dropped > dropped_noted_) {
    writer_->dropout(10);
    writer_->text('4', last_timestamp_us_,
                  std::to_string(dropped - dropped_noted_) +
                      " records dropped: the flight log's ring was full");
    dropped_noted_ = dropped;
  }
}

void FlightRecorder::run() {
  auto next_flush = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (running_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    try {
      drain();
      if (std::chrono::steady_clock::now() >= next_flush) {
        writer_->sync();
        writer_->flush();
        next_flush += std::chrono::seconds(1);
      }
    } catch (const std::exception&) {
      // A full disk: the flight goes on; what could not be written is counted as dropped.
      Slot s;
      while (ring_->try_pop(s)) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
}

}  // namespace homeward::flightlog
