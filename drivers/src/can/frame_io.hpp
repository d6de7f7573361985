#pragma once
// Private to the CAN transports: one struct can_frame per send and receive, non-blocking, on
// any socket that carries whole frames (SocketCAN raw, and the userspace bus's SOCK_SEQPACKET).

#include <linux/can.h>
#include <poll.h>
#include <sys/socket.h>

#include <cerrno>

#include "homeward/drivers/can/can_transport.hpp"

namespace homeward::drivers::detail {

inline bool send_frame(int fd, const can_frame& frame, CanStats& stats) {
  if (::send(fd, &frame, sizeof(frame), MSG_DONTWAIT | MSG_NOSIGNAL) !=
      static_cast<ssize_t>(sizeof(frame))) {
    ++stats.errors;
    return false;
  }
  ++stats.frames_out;
  return true;
}

/// 1 when a frame was read, 0 on timeout, -1 on error (counted).
inline int receive_frame(int fd, can_frame& frame, int timeout_ms, CanStats& stats) {
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r <= 0) {
    return r < 0 && errno != EINTR ? -1 : 0;
  }
  const ssize_t n = ::recv(fd, &frame, sizeof(frame), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof(frame))) {
    ++stats.frames_in;
    return 1;
  }
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
    return 0;
  }
  ++stats.errors;
  return -1;
}

}  // namespace homeward::drivers::detail
