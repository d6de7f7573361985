#include "homeward/drivers/serial/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/serial/tcp_stream.hpp"

namespace homeward::drivers {
namespace {

bool baud_constant(int baud, speed_t& out) {
  switch (baud) {
    case 9600:
      out = B9600;
      return true;
    case 19200:
      out = B19200;
      return true;
    case 38400:
      out = B38400;
      return true;
    case 57600:
      out = B57600;
      return true;
    case 115200:
      out = B115200;
      return true;
    case 230400:
      out = B230400;
      return true;
    case 460800:
      out = B460800;
      return true;
    case 500000:
      out = B500000;
      return true;
    case 921600:
      out = B921600;
      return true;
    case 1000000:
      out = B1000000;
      return true;
    case 1500000:
      out = B1500000;
      return true;
    case 2000000:
      out = B2000000;
      return true;
    case 3000000:
      out = B3000000;
      return true;
    case 4000000:
      out = B4000000;
      return true;
    default:
      return false;
  }
}

bool make_raw(int fd, speed_t speed, std::string& error) {
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    error = std::string("tcgetattr: ") + std::strerror(errno);
    return false;
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  cfsetispeed(&tio, speed);
  cfsetospeed(&tio, speed);
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    error = std::string("tcsetattr: ") + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace

SerialPort::SerialPort(std::string device, int baud) : device_(std::move(device)), baud_(baud) {}

SerialPort::~SerialPort() { close(); }

bool SerialPort::open() {
  close();
  if (is_tcp_device(device_)) {
    const int fd = open_tcp_stream(device_, 200, last_error_);
    if (fd < 0) {
      return false;
    }
    fd_ = fd;
    ++stats_.opens;
    last_error_.clear();
    return true;
  }
  speed_t speed{};
  if (!baud_constant(baud_, speed)) {
    last_error_ = device_ + ": unsupported baud rate " + std::to_string(baud_);
    return false;
  }
  const int fd = ::open(device_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    last_error_ = device_ + ": " + std::strerror(errno);
    return false;
  }
  std::string error;
  if (!make_raw(fd, speed, error)) {
    ::close(fd);
    last_error_ = device_ + ": " + error;
    return false;
  }
  tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  ++stats_.opens;
  last_error_.clear();
  return true;
}

void SerialPort::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

bool SerialPort::ensure_open(int64_t now_ns, int64_t retry_ns) {
  if (fd_ >= 0) {
    return true;
  }
  if (last_attempt_ns_ >= 0 && now_ns - last_attempt_ns_ < retry_ns) {
    return false;
  }
  last_attempt_ns_ = now_ns;
  return open();
}

void SerialPort::lost(const char* what, int err) {
  last_error_ = device_ + ": " + what + ": " + std::strerror(err);
  ++stats_.disconnects;
  close();
}

ssize_t SerialPort::read(uint8_t* buffer, std::size_t n, int timeout_ms, int wake_fd, bool* woken) {
  if (fd_ < 0) {
    return -1;
  }
  pollfd fds[2] = {{fd_, POLLIN, 0}, {wake_fd, POLLIN, 0}};
  const int r = ::poll(fds, wake_fd >= 0 ? 2 : 1, timeout_ms);
  const pollfd& p = fds[0];
  if (woken != nullptr) {
    *woken = r > 0 && wake_fd >= 0 && (fds[1].revents & POLLIN) != 0;
  }
  if (r < 0) {
    if (errno == EINTR) {
      return 0;
    }
    ++stats_.read_errors;
    lost("poll", errno);
    return -1;
  }
  if (r == 0 || p.revents == 0) {
    return 0;
  }
  if ((p.revents & (POLLERR | POLLNVAL)) != 0 ||
      ((p.revents & POLLHUP) != 0 && (p.revents & POLLIN) == 0)) {
    ++stats_.read_errors;
    lost("hang-up", EIO);
    return -1;
  }
  const ssize_t got = ::read(fd_, buffer, n);
  if (got > 0) {
    stats_.bytes_in += static_cast<uint64_t>(got);
    return got;
  }
  if (got < 0 && (errno == EAGAIN || errno == EINTR)) {
    return 0;
  }
  ++stats_.read_errors;
  lost("read", got == 0 ? EIO : errno);
  return -1;
}

bool SerialPort::write(const uint8_t* data, std::size_t n, int timeout_ms) {
  if (fd_ < 0) {
    ++stats_.write_errors;
    return false;
  }
  const int64_t deadline = monotonic_now_ns() + static_cast<int64_t>(timeout_ms) * kNsPerMs;
  while (n > 0) {
    const ssize_t w = ::write(fd_, data, n);
    if (w > 0) {
      stats_.bytes_out += static_cast<uint64_t>(w);
      data += w;
      n -= static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno != EAGAIN && errno != EINTR) {
      ++stats_.write_errors;
      lost("write", errno);
      return false;
    }
    const int64_t left_ms = (deadline - monotonic_now_ns()) / kNsPerMs;
    if (left_ms <= 0) {
      ++stats_.write_timeouts;
      return false;
    }
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, static_cast<int>(left_ms));
  }
  return true;
}

PseudoTerminal open_pseudo_terminal() {
  PseudoTerminal pty;
  char name[256] = {};
  if (openpty(&pty.master_fd, &pty.slave_fd, name, nullptr, nullptr) != 0) {
    throw std::runtime_error(std::string("openpty: ") + std::strerror(errno));
  }
  pty.slave_path = name;
  std::string error;
  // Raw on the slave side governs both directions of the line discipline.
  if (!make_raw(pty.slave_fd, B921600, error)) {
    close_pseudo_terminal(pty);
    throw std::runtime_error("pseudo-terminal " + std::string(name) + ": " + error);
  }
  fcntl(pty.master_fd, F_SETFL, fcntl(pty.master_fd, F_GETFL) | O_NONBLOCK);
  fcntl(pty.master_fd, F_SETFD, FD_CLOEXEC);
  fcntl(pty.slave_fd, F_SETFD, FD_CLOEXEC);
  return pty;
}

void close_pseudo_terminal(PseudoTerminal& pty) {
  if (pty.master_fd >= 0) {
    ::close(pty.master_fd);
  }
  if (pty.slave_fd >= 0) {
    ::close(pty.slave_fd);
  }
  pty.master_fd = -1;
  pty.slave_fd = -1;
}

}  // namespace homeward::drivers
