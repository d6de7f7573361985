#pragma once
// A TCP client stream that stands in for a serial line: `tcp:HOST:PORT`, the way users connect
// a companion to ArduPilot SITL (its SERIALn ports listen on TCP 5760 + n), or to a flight
// controller behind a serial-to-network bridge. SerialPort opens one when its device is so
// named; reads, writes, hang-ups and reopening then work as for a tty.

#include <string>

namespace homeward::drivers {

/// True when device names a TCP stream ("tcp:127.0.0.1:5762").
bool is_tcp_device(const std::string& device);

/// Connects to device's HOST:PORT (a numeric IPv4 address or a host name), waiting at most
/// timeout_ms; the socket is non-blocking, close-on-exec, with Nagle's delay off (a 50 Hz
/// setpoint must not wait for the next one). Returns the fd, or -1 with error set.
int open_tcp_stream(const std::string& device, int timeout_ms, std::string& error);

}  // namespace homeward::drivers
