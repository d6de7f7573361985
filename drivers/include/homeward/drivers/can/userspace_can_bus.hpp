#pragma once
// A CAN bus in user space for machines without AF_CAN or vcan. A hub listens on an AF_UNIX
// SOCK_SEQPACKET socket; each client connection is one "CAN socket", and each packet on it is
// one whole 16-byte struct can_frame, the same record SocketCAN's read and write carry. The hub
// gives every frame to every other client, as vcan does with loopback on (a sender does not
// receive its own frames). Frames are never split or merged: SOCK_SEQPACKET keeps boundaries.

#include <atomic>
#include <string>
#include <thread>

#include "homeward/drivers/can/can_transport.hpp"

namespace homeward::drivers {

class UserspaceCanHub {
 public:
  static constexpr int kMaxClients = 16;

  /// Listens at path (replacing a stale socket file) and serves in a thread of its own.
  explicit UserspaceCanHub(std::string path);
  ~UserspaceCanHub();
  UserspaceCanHub(const UserspaceCanHub&) = delete;
  UserspaceCanHub& operator=(const UserspaceCanHub&) = delete;

  const std::string& path() const { return path_; }
  uint64_t frames_forwarded() const { return forwarded_.load(); }
  uint64_t frames_malformed() const { return malformed_.load(); }
  int clients() const { return clients_.load(); }
  /// Stops forwarding (a silent bus) until resumed: for fault injection.
  void set_silent(bool silent) { silent_.store(silent); }

 private:
  void run();
  std::string path_;
  int listen_fd_ = -1;
  int wake_[2] = {-1, -1};
  std::atomic<bool> running_{true};
  std::atomic<bool> silent_{false};
  std::atomic<uint64_t> forwarded_{0};
  std::atomic<uint64_t> malformed_{0};
  std::atomic<int> clients_{0};
  std::thread thread_;
};

class UserspaceCanTransport final : public CanTransport {
 public:
  /// Connects to the hub at path. Throws std::runtime_error when there is none.
  explicit UserspaceCanTransport(const std::string& path);
  ~UserspaceCanTransport() override;
  bool send(const can_frame& frame) override;
  int receive(can_frame& frame, int timeout_ms) override;
  const std::string& name() const override { return name_; }
  const CanStats& stats() const override { return stats_; }

 private:
  int fd_ = -1;
  std::string name_;
  CanStats stats_;
};

}  // namespace homeward::drivers
