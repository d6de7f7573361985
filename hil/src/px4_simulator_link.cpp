#include "homeward/hil/px4_simulator_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace homeward::hil {

Px4SimulatorLink::Px4SimulatorLink(int port) : port_(port) {
  listen_fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) {
    throw std::runtime_error(std::string("simulator link: socket: ") + std::strerror(errno));
  }
  const int one = 1;
  setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      listen(listen_fd_, 1) != 0) {
    const std::string why = std::strerror(errno);
    close(listen_fd_);
    throw std::runtime_error("simulator link: cannot listen on 127.0.0.1:" + std::to_string(port) +
                             ": " + why);
  }
}

Px4SimulatorLink::~Px4SimulatorLink() {
  if (fd_ >= 0) {
    close(fd_);
  }
  close(listen_fd_);
}

bool Px4SimulatorLink::accept(int timeout_ms) {
  pollfd p{listen_fd_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) {
    return false;
  }
  fd_ = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd_ >= 0) {
    // One small message per lockstep step each way: Nagle would hold each for the next.
    const int one = 1;
    setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  }
  return fd_ >= 0;
}

template <class M>
void Px4SimulatorLink::send_message(const M& m) {
  uint8_t frame[drivers::mavlink::kMaxFrameLength];
  const std::size_t n = encoder_.encode(m, frame);
  std::size_t sent = 0;
  while (sent < n) {
    const ssize_t r = ::send(fd_, frame + sent, n - sent, MSG_NOSIGNAL);
    if (r < 0 && errno == EINTR) {
      continue;
    }
    if (r <= 0) {
      throw std::runtime_error("simulator link on port " + std::to_string(port_) +
                               ": PX4 closed it (" + std::strerror(errno) + ")");
    }
    sent += static_cast<std::size_t>(r);
  }
}

void Px4SimulatorLink::send(const drivers::mavlink::HilSensor& m) { send_message(m); }
void Px4SimulatorLink::send(const drivers::mavlink::HilGps& m) { send_message(m); }

bool Px4SimulatorLink::read_some(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) {
    return false;
  }
  uint8_t buffer[2048];
  const ssize_t n = recv(fd_, buffer, sizeof(buffer), 0);
  if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) {
    throw std::runtime_error("simulator link on port " + std::to_string(port_) + ": PX4 closed it");
  }
  for (std::size_t taken = 0; n > 0 && taken < static_cast<std::size_t>(n);) {
    taken += parser_.push(buffer + taken, static_cast<std::size_t>(n) - taken);
  }
  return n > 0;
}

bool Px4SimulatorLink::receive_actuators(drivers::mavlink::HilActuatorControls& out,
                                         int timeout_ms) {
  using drivers::mavlink::HilActuatorControls;
  drivers::mavlink::Frame f;
  for (;;) {
    while (parser_.next(f)) {
      ++frames_;
      if (f.msgid == HilActuatorControls::kId) {
        drivers::mavlink::unpack(f.payload.data(), f.len, out);
        return true;
      }
      // HEARTBEAT at connect, SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION (not needed: the
      // bench is the truth and says so in its own report).
    }
    if (!read_some(timeout_ms)) {
      return false;
    }
  }
}

}  // namespace homeward::hil
