#include "homeward/drivers/can/userspace_can_bus.hpp"
#include "frame_io.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace homeward::drivers {
namespace {

sockaddr_un address_of(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof(addr.sun_path)) {
    throw std::runtime_error("userspace CAN bus path too long: " + path);
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

// A frame is well formed when its length fits classic CAN and no bit beyond the identifier,
// EFF, RTR and ERR flags is set.
bool well_formed(const can_frame& f) {
  if (f.can_dlc > CAN_MAX_DLEN) {
    return false;
  }
  if ((f.can_id & CAN_EFF_FLAG) == 0 && (f.can_id & CAN_EFF_MASK & ~CAN_SFF_MASK) != 0) {
    return false;
  }
  return true;
}

}  // namespace

UserspaceCanHub::UserspaceCanHub(std::string path) : path_(std::move(path)) {
  const sockaddr_un addr = address_of(path_);
  listen_fd_ = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) {
    throw std::runtime_error("userspace CAN hub: socket: " + std::string(std::strerror(errno)));
  }
  unlink(path_.c_str());  // a socket file left by a hub that crashed
  if (bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0 ||
      listen(listen_fd_, kMaxClients) < 0) {
    const int err = errno;
    close(listen_fd_);
    throw std::runtime_error("userspace CAN hub at " + path_ + ": " + std::strerror(err));
  }
  if (pipe2(wake_, O_CLOEXEC | O_NONBLOCK) != 0) {
    close(listen_fd_);
    throw std::runtime_error("userspace CAN hub: pipe failed");
  }
  thread_ = std::thread([this] { run(); });
}

UserspaceCanHub::~UserspaceCanHub() {
  running_ = false;
  const char c = 1;
  [[maybe_unused]] const ssize_t w = write(wake_[1], &c, 1);
  if (thread_.joinable()) {
    thread_.join();
  }
  close(listen_fd_);
  close(wake_[0]);
  close(wake_[1]);
  unlink(path_.c_str());
}

void UserspaceCanHub::run() {
  std::array<int, kMaxClients> clients{};
  clients.fill(-1);
  while (running_.load()) {
    std::array<pollfd, kMaxClients + 2> fds{};
    fds[0] = {listen_fd_, POLLIN, 0};
    fds[1] = {wake_[0], POLLIN, 0};
    for (int i = 0; i < kMaxClients; ++i) {
      fds[static_cast<std::size_t>(i) + 2] = {clients[static_cast<std::size_t>(i)], POLLIN, 0};
    }
    if (poll(fds.data(), fds.size(), 200) <= 0) {
      continue;
    }
    if ((fds[0].revents & POLLIN) != 0) {
      const int c = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (c >= 0) {
        bool placed = false;
        for (auto& slot : clients) {
          if (slot < 0) {
            slot = c;
            placed = true;
            clients_.fetch_add(1);
            break;
          }
        }
        if (!placed) {
          close(c);  // the bus is full
        }
      }
    }
    for (int i = 0; i < kMaxClients; ++i) {
      const pollfd& p = fds[static_cast<std::size_t>(i) + 2];
      if (p.fd < 0 || p.revents == 0) {
        continue;
      }
      can_frame frame{};
      const ssize_t n = recv(p.fd, &frame, sizeof(frame), 0);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
        close(p.fd);
        clients[static_cast<std::size_t>(i)] = -1;
        clients_.fetch_sub(1);
        continue;
      }
      if (n < 0) {
        continue;
      }
      if (n != static_cast<ssize_t>(sizeof(frame)) || !well_formed(frame)) {
        malformed_.fetch_add(1);  // dropped and counted, as a CAN controller drops a bad frame
        continue;
      }
      if (silent_.load()) {
        continue;
      }
      for (int j = 0; j < kMaxClients; ++j) {
        const int other = clients[static_cast<std::size_t>(j)];
        if (j != i && other >= 0) {
          // A full receiver loses the frame, as a CAN socket with a full queue does.
          [[maybe_unused]] const ssize_t s =
              send(other, &frame, sizeof(frame), MSG_DONTWAIT | MSG_NOSIGNAL);
        }
      }
      forwarded_.fetch_add(1);
    }
  }
  for (int c : clients) {
    if (c >= 0) {
      close(c);
    }
  }
}

UserspaceCanTransport::UserspaceCanTransport(const std::string& path) : name_("ucan:" + path) {
  const sockaddr_un addr = address_of(path);
  fd_ = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd_ < 0 || connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    const int err = errno;
    if (fd_ >= 0) {
      close(fd_);
    }
    throw std::runtime_error(name_ + ": no userspace CAN hub there (" + std::strerror(err) + ")");
  }
}

UserspaceCanTransport::~UserspaceCanTransport() {
  if (fd_ >= 0) {
    close(fd_);
  }
}

bool UserspaceCanTransport::send(const can_frame& frame) {
  return detail::send_frame(fd_, frame, stats_);
}

int UserspaceCanTransport::receive(can_frame& frame, int timeout_ms) {
  return detail::receive_frame(fd_, frame, timeout_ms, stats_);
}

}  // namespace homeward::drivers
