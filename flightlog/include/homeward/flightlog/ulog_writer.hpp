#pragma once
// A ULog file writer: PX4's flight-log format (docs.px4.io, "ULog File Format"), so that
// PlotJuggler, PX4 Flight Review, pyulog and Foxglove open homeward's logs. The file is a
// 16-byte header (magic "ULog" 01 12 35, version 1, start time in microseconds), then the
// definitions (flag bits 'B', information 'I', formats 'F'), then the data: subscriptions 'A',
// data 'D' (each starting with its uint64_t timestamp in microseconds), logged strings 'L',
// dropouts 'O' and sync markers 'S'. Little endian throughout, fields packed in the order of
// their format (no padding).
//
// Not thread-safe: one thread writes (FlightRecorder's writer thread).

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace homeward::flightlog {

class UlogWriter {
 public:
  /// Creates (truncates) path and writes the header. Throws std::runtime_error with the path.
  UlogWriter(const std::string& path, uint64_t start_us);
  ~UlogWriter();
  UlogWriter(const UlogWriter&) = delete;
  UlogWriter& operator=(const UlogWriter&) = delete;

  // Definitions: before the first add_subscription.
  void info(const std::string& key, const std::string& value);  // "char[N] key"
  /// format: "name:type field;type field;..." with the first field "uint64_t timestamp".
  void format(const std::string& format);

  // Data.
  void add_subscription(uint16_t msg_id, const std::string& name, uint8_t multi_id = 0);
  void data(uint16_t msg_id, const uint8_t* payload, std::size_t n);
  /// level: the syslog levels as ASCII digits, '0' emergency .. '7' debug (ULog 'L').
  void text(char level, uint64_t timestamp_us, const std::string& message);
  void dropout(uint16_t duration_ms);
  void sync();

  void flush();
  const std::string& path() const { return path_; }
  uint64_t bytes() const { return bytes_; }

 private:
  void message(char type, const uint8_t* payload, std::size_t n);
  void raw(const void* data, std::size_t n);

  std::string path_;
  std::FILE* file_ = nullptr;
  uint64_t bytes_ = 0;
  std::vector<uint8_t> scratch_;
};

/// A CLOCK_MONOTONIC time in ns as ULog's microsecond timestamp (0 for an unset time).
inline uint64_t to_us(int64_t ns) { return ns > 0 ? static_cast<uint64_t>(ns / 1000) : 0; }
/// A double as the float field it is logged in.
inline float as_float(double v) { return static_cast<float>(v); }

/// Packs fields little endian, in order, into a fixed buffer: one ULog data payload.
class UlogPacker {
 public:
  UlogPacker(uint8_t* buffer, std::size_t capacity) : buffer_(buffer), capacity_(capacity) {}
  template <class T>
  UlogPacker& put(T value) {
    static_assert(std::is_arithmetic_v<T>, "ULog fields are numbers");
    if (size_ + sizeof(T) <= capacity_) {
      std::memcpy(buffer_ + size_, &value, sizeof(T));  // the host is little endian (x86, ARM)
      size_ += sizeof(T);
    } else {
      overflow_ = true;
    }
    return *this;
  }
  std::size_t size() const { return size_; }
  bool overflow() const { return overflow_; }

 private:
  uint8_t* buffer_;
  std::size_t capacity_;
  std::size_t size_ = 0;
  bool overflow_ = false;
};

}  // namespace homeward::flightlog
