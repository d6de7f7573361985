#include "homeward/drivers/udp/udp_socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace homeward::drivers {

sockaddr_in parse_udp_address(const std::string& address) {
  const auto colon = address.rfind(':');
  sockaddr_in a{};
  a.sin_family = AF_INET;
  int port = -1;
  try {
    port = colon == std::string::npos ? -1 : std::stoi(address.substr(colon + 1));
  } catch (const std::exception&) {
    port = -1;
  }
  if (port < 0 || port > 65535 ||
      inet_pton(AF_INET, address.substr(0, colon).c_str(), &a.sin_addr) != 1) {
    throw std::invalid_argument("'" + address + "' is not an IPv4 host:port");
  }
  a.sin_port = htons(static_cast<uint16_t>(port));
  return a;
}

UdpSocket::UdpSocket(const std::string& bind_address) {
  const sockaddr_in a = parse_udp_address(bind_address);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    throw std::runtime_error(std::string("udp socket: ") + std::strerror(errno));
  }
  // No SO_REUSEADDR: UDP has no TIME_WAIT to wait out on a restart, and with it Linux lets a
  // second socket bind a port already taken, and even hands out a taken one for port 0 (two
  // missions of a parallel ctest then read each other's ground link). Taken is an error.
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
    const int err = errno;
    ::close(fd_);
    throw std::runtime_error("udp bind " + bind_address + ": " + std::strerror(err));
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

void UdpSocket::set_peer(const std::string& address) {
  peer_ = parse_udp_address(address);
  have_peer_ = true;
}

bool UdpSocket::send(const uint8_t* data, std::size_t n) {
  if (!have_peer_ || n == 0) {
    return false;
  }
  return ::sendto(fd_, data, n, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof(peer_)) ==
         static_cast<ssize_t>(n);
}

std::size_t UdpSocket::receive(uint8_t* buffer, std::size_t capacity, int timeout_ms) {
  if (timeout_ms > 0) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) {
      return 0;
    }
  }
  sockaddr_in from{};
  socklen_t len = sizeof(from);
  const ssize_t r = ::recvfrom(fd_, buffer, capacity, 0, reinterpret_cast<sockaddr*>(&from), &len);
  if (r <= 0) {
    return 0;
  }
  if (!have_peer_) {
    peer_ = from;  // answer the ground station where it is
    have_peer_ = true;
  }
  return static_cast<std::size_t>(r);
}

uint16_t UdpSocket::local_port() const {
  sockaddr_in a{};
  socklen_t len = sizeof(a);
  getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

}  // namespace homeward::drivers
