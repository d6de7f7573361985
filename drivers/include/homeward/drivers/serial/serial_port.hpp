#pragma once
// A serial line through termios: raw 8N1, no flow control, non-blocking reads with poll(2),
// writes that never block longer than asked, and reopening after the device disappears (a
// USB adapter unplugged, a pseudo-terminal's master closed). Errors are counted, not thrown.

#include <sys/types.h>

#include <cstdint>
#include <string>

namespace homeward::drivers {

struct SerialStats {
  uint64_t bytes_in = 0;
  uint64_t bytes_out = 0;
  uint64_t read_errors = 0;
  uint64_t write_errors = 0;
  uint64_t write_timeouts = 0;  // a write that could not finish in time (bytes dropped)
  uint64_t opens = 0;
  uint64_t disconnects = 0;
};

class SerialPort {
 public:
  /// baud: a standard rate from 9600 to 4000000 (pseudo-terminals accept any of them).
  SerialPort(std::string device, int baud);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens and configures the device. False (and last_error()) on failure.
  bool open();
  void close();
  bool is_open() const { return fd_ >= 0; }

  /// Opens the device if it is closed and the last attempt was at least retry_ns ago.
  bool ensure_open(int64_t now_ns, int64_t retry_ns = 500'000'000);

  /// Waits up to timeout_ms for input and reads what is there. Returns the number of bytes read,
  /// 0 on timeout, or -1 if the device went away (the port is then closed; see ensure_open).
  /// With a wake_fd (an eventfd, WakeSignal), the wait also ends when that becomes readable,
  /// and *woken says so (the caller drains it).
  ssize_t read(uint8_t* buffer, std::size_t n, int timeout_ms, int wake_fd = -1,
               bool* woken = nullptr);

  /// Writes all n bytes, waiting at most timeout_ms for room. False if the device went away or
  /// the line is too slow (what was not written is dropped and counted).
  bool write(const uint8_t* data, std::size_t n, int timeout_ms);

  int fd() const { return fd_; }
  const std::string& device() const { return device_; }
  const SerialStats& stats() const { return stats_; }
  const std::string& last_error() const { return last_error_; }

 private:
  void lost(const char* what, int err);

  std::string device_;
  int baud_;
  int fd_ = -1;
  int64_t last_attempt_ns_ = -1;
  SerialStats stats_;
  std::string last_error_;
};

/// A pseudo-terminal pair, both ends raw: the slave's path behaves like /dev/ttyUSB0 for the
/// process that opens it, and the master is the "other end of the cable" (tests, the bench).
struct PseudoTerminal {
  int master_fd = -1;
  std::string slave_path;
  /// Kept open so that the slave end stays valid while no client has it open.
  int slave_fd = -1;
};

/// Opens a raw pseudo-terminal pair. Throws std::runtime_error on failure.
PseudoTerminal open_pseudo_terminal();
void close_pseudo_terminal(PseudoTerminal& pty);

}  // namespace homeward::drivers
