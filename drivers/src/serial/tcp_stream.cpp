#include "homeward/drivers/serial/tcp_stream.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace homeward::drivers {

namespace {
constexpr const char* kPrefix = "tcp:";
}

bool is_tcp_device(const std::string& device) { return device.rfind(kPrefix, 0) == 0; }

int open_tcp_stream(const std::string& device, int timeout_ms, std::string& error) {
  const std::string spec = device.substr(std::strlen(kPrefix));
  const auto colon = spec.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size()) {
    error = device + ": expected tcp:HOST:PORT";
    return -1;
  }
  const std::string host = spec.substr(0, colon);
  const std::string port = spec.substr(colon + 1);
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    error = device + ": " + gai_strerror(rc);
    return -1;
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    error = device + ": socket: " + std::strerror(errno);
    freeaddrinfo(found);
    return -1;
  }
  int rc = ::connect(fd, found->ai_addr, found->ai_addrlen);
  freeaddrinfo(found);
  if (rc != 0 && errno == EINPROGRESS) {
    pollfd p{fd, POLLOUT, 0};
    rc = ::poll(&p, 1, timeout_ms) == 1 ? 0 : -1;
    int so_error = rc == 0 ? 0 : ETIMEDOUT;
    socklen_t len = sizeof(so_error);
    if (rc == 0) {
      getsockopt(fd, SOL_SOCKET, SO_ERROR, &so_error, &len);
    }
    errno = so_error;
    rc = so_error == 0 ? 0 : -1;
  }
  if (rc != 0) {
    error = device + ": connect: " + std::strerror(errno);
    ::close(fd);
    return -1;
  }
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  return fd;
}

}  // namespace homeward::drivers
