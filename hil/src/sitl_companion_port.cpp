#include "homeward/hil/sitl_companion_port.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include "homeward/common/clock.hpp"

namespace homeward::hil {

std::unique_ptr<SitlCompanionPort> SitlCompanionPort::tcp(int tcp_port) {
  std::unique_ptr<SitlCompanionPort> p(new SitlCompanionPort());
  p->tcp_ =
      std::make_unique<drivers::SerialPort>("tcp:127.0.0.1:" + std::to_string(tcp_port), 921600);
  return p;
}

std::unique_ptr<SitlCompanionPort> SitlCompanionPort::pty() {
  std::unique_ptr<SitlCompanionPort> p(new SitlCompanionPort());
  p->pty_ = drivers::open_pseudo_terminal();  // raw, master non-blocking
  return p;
}

SitlCompanionPort::~SitlCompanionPort() { drivers::close_pseudo_terminal(pty_); }

std::vector<std::string> SitlCompanionPort::sitl_arguments() const {
  if (!is_pty()) {
    return {};
  }
  // SERIAL1_BAUD 921 in homeward.parm; a pseudo-terminal carries any rate.
  return {"--serial1", "uart:" + pty_.slave_path + ":921600"};
}

bool SitlCompanionPort::connect(int64_t now_ns) {
  return !is_pty() && !tcp_->is_open() && tcp_->ensure_open(now_ns, kNsPerSecond / 5);
}

bool SitlCompanionPort::connected() const { return is_pty() || tcp_->is_open(); }

ssize_t SitlCompanionPort::read(uint8_t* buffer, std::size_t n) {
  if (!is_pty()) {
    return tcp_->is_open() ? std::max<ssize_t>(0, tcp_->read(buffer, n, 0)) : 0;
  }
  const ssize_t got = ::read(pty_.master_fd, buffer, n);
  return got > 0 ? got : 0;  // EAGAIN: nothing yet; EIO: SITL has not opened its end yet
}

void SitlCompanionPort::write(const uint8_t* data, std::size_t n) {
  if (!is_pty()) {
    if (tcp_->is_open()) {
      tcp_->write(data, n, 5);
    }
    return;
  }
  for (int waits = 0; n > 0 && waits < 5;) {
    const ssize_t put = ::write(pty_.master_fd, data, n);
    if (put > 0) {
      data += put;
      n -= static_cast<std::size_t>(put);
    } else if (put < 0 && errno != EAGAIN && errno != EINTR) {
      return;
    } else {
      pollfd fd{pty_.master_fd, POLLOUT, 0};
      poll(&fd, 1, 1);
      ++waits;
    }
  }
}

}  // namespace homeward::hil
