#pragma once
// A non-blocking UDP socket bound to a local port, sending to one peer (the ground link's
// radio bridge or the ground station). Addresses are "host:port" (IPv4).

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace homeward::drivers {

class UdpSocket {
 public:
  /// Binds to bind_address ("0.0.0.0:14551"; port 0: any). Throws std::runtime_error.
  explicit UdpSocket(const std::string& bind_address);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Sets where send() goes. Throws std::invalid_argument for a malformed address.
  void set_peer(const std::string& address);
  /// With no peer set, answers whoever sent the last datagram (a ground station's port).
  bool send(const uint8_t* data, std::size_t n);
  /// A datagram into buffer, waiting up to timeout_ms (0: none). Returns its size, 0 if none.
  std::size_t receive(uint8_t* buffer, std::size_t capacity, int timeout_ms = 0);
  uint16_t local_port() const;
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  sockaddr_in peer_{};
  bool have_peer_ = false;
};

/// "host:port" to a socket address; throws std::invalid_argument naming the text.
sockaddr_in parse_udp_address(const std::string& address);

}  // namespace homeward::drivers
