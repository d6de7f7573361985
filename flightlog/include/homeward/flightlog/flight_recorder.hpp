#pragma once
// A flight's log, written without ever blocking its producer: the producing thread (the control
// loop, perception's frame thread) copies each record into a wait-free SPSC ring; a writer
// thread of normal priority drains it into a ULog file (ulog_writer.hpp) every 10 ms, flushes
// once a second, and writes a sync marker with it. A record that finds the ring full is
// dropped and counted, and the writer puts a dropout and a logged line in the file where it
// happened, so a reader sees the gap rather than a silent hole.
//
// One file per run of the process (a flight, from start to stop), named
// <dir>/<process>-<UTC date-time>.ulg. Threads: record() and text() from one producer thread;
// start(), stop() and the accessors from the owner.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "homeward/common/spsc_ring.hpp"

namespace homeward::flightlog {

class UlogWriter;

/// A topic: its name and fields, in ULog's format syntax; the first field must be
/// "uint64_t timestamp" (microseconds).
struct Topic {
  std::string name;
  std::string fields;
};

class FlightRecorder {
 public:
  static constexpr std::size_t kMaxPayload = 240;
  static constexpr std::size_t kMaxText = 200;
  static constexpr std::size_t kRing = 1024;

  /// Creates the file and writes the definitions. path_or_dir: a directory (the file is named
  /// as above) or a path ending in ".ulg". Throws std::runtime_error naming the path.
  FlightRecorder(const std::string& path_or_dir, const std::string& process,
                 const std::vector<Topic>& topics, uint64_t start_us);
  /// A process's flight log: none when dir is empty, else created there (the start time is
  /// now on CLOCK_MONOTONIC, the clock the records are stamped with) and started.
  static std::unique_ptr<FlightRecorder> start_in(const std::string& dir,
                                                  const std::string& process,
                                                  const std::vector<Topic>& topics);
  ~FlightRecorder();
  FlightRecorder(const FlightRecorder&) = delete;
  FlightRecorder& operator=(const FlightRecorder&) = delete;

  void start();
  /// Drains what is left, flushes and closes the file.
  void stop();

  // Producer side: wait-free, allocation-free.
  bool record(uint16_t topic, const uint8_t* payload, std::size_t n) noexcept;
  /// level '0' (emergency) .. '7' (debug), as ULog's logged strings; truncated to kMaxText.
  bool text(char level, uint64_t timestamp_us, const char* message) noexcept;

  const std::string& path() const { return path_; }
  uint64_t dropped() const { return dropped_.load(); }
  uint64_t written() const { return written_.load(); }

 private:
  struct Slot {
    uint16_t topic = 0;  // kTextTopic: a logged string
    uint16_t size = 0;
    char level = '6';
    uint64_t timestamp_us = 0;
    uint8_t bytes[kMaxPayload > kMaxText ? kMaxPayload : kMaxText];
  };
  static constexpr uint16_t kTextTopic = 0xFFFF;
  void run();
  void drain();

  std::string path_;
  std::unique_ptr<UlogWriter> writer_;
  std::unique_ptr<SpscRing<Slot, kRing>> ring_;
  std::atomic<uint64_t> dropped_{0};
  std::atomic<uint64_t> written_{0};
  uint64_t dropped_noted_ = 0;  // the writer's: drops already marked in the file
  uint64_t last_timestamp_us_ = 0;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace homeward::flightlog
