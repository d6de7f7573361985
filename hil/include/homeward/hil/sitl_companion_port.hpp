#pragma once
// The bench's end of the cable to a firmware's companion serial port (TELEM2, where a companion
// computer is wired): ArduPilot SITL's SERIAL1, or a MAVLink instance PX4 SITL starts on a
// pseudo-terminal (px4_sitl_physics.hpp).
// In lockstep it is SITL's TCP port (5762 + 10 N): the bench and SITL share one simulated
// clock and a socket loses nothing. On the wall clock it is a pseudo-terminal whose slave SITL
// opens as a serial device (`--serial1 uart:/dev/pts/N:921600`, SITL's UARTDriver with termios,
// as on a flight controller's UART); the bench holds the master and bridges it to the pty
// homeward-control opens, the way `socat pty pty` bridges two programs that each want a tty.
// Two pseudo-terminals, because each program opens a *slave* by path and a master cannot be.

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "homeward/drivers/serial/serial_port.hpp"

namespace homeward::hil {

class SitlCompanionPort {
 public:
  /// SITL's SERIAL1 on TCP port `tcp_port` (lockstep).
  static std::unique_ptr<SitlCompanionPort> tcp(int tcp_port);
  /// SITL's SERIAL1 on a new pseudo-terminal (wall clock). Throws when none can be opened.
  static std::unique_ptr<SitlCompanionPort> pty();
  ~SitlCompanionPort();
  SitlCompanionPort(const SitlCompanionPort&) = delete;
  SitlCompanionPort& operator=(const SitlCompanionPort&) = delete;

  /// The pseudo-terminal's slave, the device the firmware opens (PX4: `mavlink start -d`).
  const std::string& device() const { return pty_.slave_path; }
  /// SITL's command-line arguments for this wiring: `--serial1 uart:PATH:921600`, or none.
  std::vector<std::string> sitl_arguments() const;
  /// Connects the TCP port if it is not yet (retried every 0.2 s: SITL listens once booted).
  /// True on the call that connected it; a pty is connected from the start.
  bool connect(int64_t now_ns);
  bool connected() const;
  /// What SITL sent; 0 when nothing is there, never blocks.
  ssize_t read(uint8_t* buffer, std::size_t n);
  /// Writes to SITL, waiting at most a few milliseconds for room; what does not fit is dropped
  /// (a UART's FIFO overflows the same way).
  void write(const uint8_t* data, std::size_t n);

 private:
  SitlCompanionPort() = default;
  bool is_pty() const { return tcp_ == nullptr; }

  std::unique_ptr<drivers::SerialPort> tcp_;
  drivers::PseudoTerminal pty_;  // when there is no TCP port
};

}  // namespace homeward::hil
