// homeward-ipc-bench: one-way latency of homeward's messages between two processes, through
// iceoryx as the processes use it (a WaitSet wake-up, and polling take()), and through a
// Unix-domain socket with the copies a socket needs, measured in the same run.
//
// Method: a sender and a receiver process ping-pong. The sender stamps CLOCK_MONOTONIC (one
// clock for the whole host) into the message just before it is published or written; the
// receiver reads the clock as soon as the message is available to it (take() returned, or the
// last byte was read) and sends a small pong back; the sender waits for the pong before the
// next ping, so no message ever waits in a queue. The image pixels are written by the camera in
// place in both cases (into the loaned chunk, or into the sender's buffer), so what is timed is
// transport alone: zero copies for iceoryx, two (into and out of the kernel) for the socket.

#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/data_waiter.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/roudi_process.hpp"
#include "homeward/ipc/runtime.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace {

using homeward::monotonic_now_ns;
using namespace homeward::ipc;

enum class Transport { kIceoryxWaitSet, kIceoryxPoll, kSocket };
enum class Payload { kSnapshot, kFrame };

constexpr Topic kPingSnapshot{"homeward-bench", "ping", "LocalizationSnapshot"};
constexpr Topic kPingFrame{"homeward-bench", "ping", "StereoFrame"};
constexpr Topic kPong{"homeward-bench", "pong", "OperatorCommand"};
constexpr uint16_t kFrameWidth = 672;
constexpr uint16_t kFrameHeight = 376;
constexpr int64_t kSetupTimeoutNs = 10'000'000'000;

struct Percentiles {
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
};

Percentiles percentiles(std::vector<int64_t> ns) {
  Percentiles p;
  if (ns.empty()) {
    return p;
  }
  std::sort(ns.begin(), ns.end());
  auto at = [&ns](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1) + 0.5);
    return static_cast<double>(ns[i]) / 1e3;
  };
  p.p50_us = at(0.50);
  p.p99_us = at(0.99);
  p.max_us = static_cast<double>(ns.back()) / 1e3;
  return p;
}

void pin_to_cpu(int cpu) {
  if (cpu < 0) {
    return;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  sched_setaffinity(0, sizeof(set), &set);
}

void write_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w <= 0) {
      if (w < 0 && errno == EINTR) {
        continue;
      }
      throw std::runtime_error(std::string("write: ") + std::strerror(errno));
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void read_all(int fd, void* data, std::size_t n) {
  auto* p = static_cast<uint8_t*>(data);
  while (n > 0) {
    const ssize_t r = read(fd, p, n);
    if (r <= 0) {
      if (r < 0 && errno == EINTR) {
        continue;
      }
      throw std::runtime_error(r == 0 ? "peer closed"
                                      : std::string("read: ") + std::strerror(errno));
    }
    p += r;
    n -= static_cast<std::size_t>(r);
  }
}

// Bytes of a StereoFrame that travel over a socket: the header, then the used pixels.
constexpr std::size_t kFrameHeaderBytes = offsetof(StereoFrame, left);

template <class T>
int64_t stamp_of(const T& m) {
  if constexpr (std::is_same_v<T, StereoFrame>) {
    return m.t_ns;
  } else {
    return m.publish_t_ns;
  }
}

template <class T>
void stamp(T& m, int64_t t) {
  if constexpr (std::is_same_v<T, StereoFrame>) {
    m.width = kFrameWidth;
    m.height = kFrameHeight;
    m.t_ns = t;
  } else {
    m.publish_t_ns = t;
  }
}

// Waits for a message on sub: by WaitSet or by spinning on take().
template <class T, class Visit>
void receive(Subscriber<T>& sub, DataWaiter<T>* waiter, Visit&& visit) {
  for (;;) {
    if (sub.take(visit)) {
      return;
    }
    if (waiter != nullptr) {
      waiter->wait(1'000'000'000);
    }
  }
}

template <class T>
std::vector<int64_t> iceoryx_receiver(const Topic& ping_topic, bool use_waitset, int count) {
  init_runtime("homeward-bench-rx-" + std::to_string(getpid()));
  Subscriber<T> ping(ping_topic, SubscriberOptions{.queue_capacity = 4});
  Publisher<OperatorCommand> pong(kPong);
  std::optional<DataWaiter<T>> waiter;
  if (use_waitset) {
    waiter.emplace(ping);
  }
  if (!ping.wait_for_subscription(kSetupTimeoutNs) || !pong.wait_for_subscribers(kSetupTimeoutNs)) {
    throw std::runtime_error("receiver: no connection to the sender");
  }
  std::vector<int64_t> latencies;
  latencies.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    int64_t latency = 0;
    receive(ping, waiter ? &*waiter : nullptr,
            [&latency](const T& m) { latency = monotonic_now_ns() - stamp_of(m); });
    latencies.push_back(latency);
    pong.publish([i](OperatorCommand& c) { c.sequence = static_cast<uint32_t>(i); });
  }
  return latencies;
}

template <class T>
void iceoryx_sender(const Topic& ping_topic, bool use_waitset, int count) {
  init_runtime("homeward-bench-tx-" + std::to_string(getpid()));
  Publisher<T> ping(ping_topic);
  Subscriber<OperatorCommand> pong(kPong, SubscriberOptions{.queue_capacity = 4});
  std::optional<DataWaiter<OperatorCommand>> waiter;
  if (use_waitset) {
    waiter.emplace(pong);
  }
  if (!ping.wait_for_subscribers(kSetupTimeoutNs) || !pong.wait_for_subscription(kSetupTimeoutNs)) {
    throw std::runtime_error("sender: no connection to the receiver");
  }
  for (int i = 0; i < count; ++i) {
    while (!ping.publish([](T& m) { stamp(m, monotonic_now_ns()); })) {
      sched_yield();  // pool momentarily empty: the receiver still holds the last chunk
    }
    receive(pong, waiter ? &*waiter : nullptr, [](const OperatorCommand&) {});
  }
}

template <class T>
std::vector<int64_t> socket_receiver(int fd, int count) {
  auto buffer = std::make_unique<T>();
  std::vector<int64_t> latencies;
  latencies.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    if constexpr (std::is_same_v<T, StereoFrame>) {
      read_all(fd, buffer.get(), kFrameHeaderBytes);
      read_all(fd, buffer->left, buffer->pixels());
      read_all(fd, buffer->right, buffer->pixels());
    } else {
      read_all(fd, buffer.get(), sizeof(T));
    }
    latencies.push_back(monotonic_now_ns() - stamp_of(*buffer));
    const uint8_t pong = 1;
    write_all(fd, &pong, 1);
  }
  return latencies;
}

template <class T>
void socket_sender(int fd, int count) {
  auto buffer = std::make_unique<T>();
  if constexpr (std::is_same_v<T, StereoFrame>) {
    std::memset(buffer->left, 0x5a, sizeof(buffer->left));
    std::memset(buffer->right, 0xa5, sizeof(buffer->right));
  }
  for (int i = 0; i < count; ++i) {
    stamp(*buffer, monotonic_now_ns());
    if constexpr (std::is_same_v<T, StereoFrame>) {
      iovec iov[3] = {{buffer.get(), kFrameHeaderBytes},
                      {buffer->left, buffer->pixels()},
                      {buffer->right, buffer->pixels()}};
      // writev may write part of it; finish the rest with plain writes.
      const ssize_t w = writev(fd, iov, 3);
      if (w < 0) {
        throw std::runtime_error(std::string("writev: ") + std::strerror(errno));
      }
      std::size_t done = static_cast<std::size_t>(w);
      for (const auto& v : iov) {
        if (done >= v.iov_len) {
          done -= v.iov_len;
          continue;
        }
        write_all(fd, static_cast<const uint8_t*>(v.iov_base) + done, v.iov_len - done);
        done = 0;
      }
    } else {
      write_all(fd, buffer.get(), sizeof(T));
    }
    uint8_t pong = 0;
    read_all(fd, &pong, 1);
  }
}

template <class T>
std::vector<int64_t> run_case(Transport transport, const Topic& topic, int count, bool pin) {
  int results[2];
  if (pipe(results) != 0) {
    throw std::runtime_error("pipe failed");
  }
  int sockets[2] = {-1, -1};
  if (transport == Transport::kSocket) {
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, sockets) != 0) {
      throw std::runtime_error("socketpair failed");
    }
    const int size = 4 << 20;  // room for a whole frame, capped by the kernel's wmem_max
    for (int fd : sockets) {
      setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &size, sizeof(size));
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, sizeof(size));
    }
  }
  const bool waitset = transport == Transport::kIceoryxWaitSet;

  const pid_t rx = fork();
  if (rx == 0) {
    alarm(120);  // never hang a benchmark run
    pin_to_cpu(pin ? 1 : -1);
    try {
      const auto lat = transport == Transport::kSocket ? socket_receiver<T>(sockets[1], count)
                                                       : iceoryx_receiver<T>(topic, waitset, count);
      const uint64_t n = lat.size();
      write_all(results[1], &n, sizeof(n));
      write_all(results[1], lat.data(), n * sizeof(int64_t));
      _exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "homeward-ipc-bench receiver: %s\n", e.what());
      _exit(1);
    }
  }
  const pid_t tx = fork();
  if (tx == 0) {
    alarm(120);
    pin_to_cpu(pin ? 0 : -1);
    try {
      if (transport == Transport::kSocket) {
        socket_sender<T>(sockets[0], count);
      } else {
        iceoryx_sender<T>(topic, waitset, count);
      }
      _exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "homeward-ipc-bench sender: %s\n", e.what());
      _exit(1);
    }
  }
  close(results[1]);
  if (sockets[0] >= 0) {
    close(sockets[0]);
    close(sockets[1]);
  }
  std::vector<int64_t> latencies;
  uint64_t n = 0;
  if (read(results[0], &n, sizeof(n)) == static_cast<ssize_t>(sizeof(n))) {
    latencies.resize(n);
    read_all(results[0], latencies.data(), n * sizeof(int64_t));
  }
  close(results[0]);
  int status_rx = 0;
  int status_tx = 0;
  waitpid(rx, &status_rx, 0);
  waitpid(tx, &status_tx, 0);
  if (!WIFEXITED(status_rx) || WEXITSTATUS(status_rx) != 0 || !WIFEXITED(status_tx) ||
      WEXITSTATUS(status_tx) != 0 || latencies.size() != static_cast<std::size_t>(count)) {
    throw std::runtime_error("a benchmark process failed");
  }
  return latencies;
}

struct Row {
  Percentiles snapshot;
  Percentiles frame;
};

template <class T>
Percentiles measure(Transport transport, const Topic& topic, int count, int warmup, bool pin) {
  auto lat = run_case<T>(transport, topic, count + warmup, pin);
  lat.erase(lat.begin(), lat.begin() + warmup);
  return percentiles(std::move(lat));
}

void print_json_row(const char* name, const Row& r, bool last) {
  auto obj = [](const Percentiles& p) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "{\"p50_us\": %.2f, \"p99_us\": %.2f, \"max_us\": %.2f}",
                  p.p50_us, p.p99_us, p.max_us);
    return std::string(buf);
  };
  std::printf("\"%s\": {\"snapshot\": %s, \"stereo_frame\": %s}%s", name, obj(r.snapshot).c_str(),
              obj(r.frame).c_str(), last ? "" : ", ");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-ipc-bench: one-way IPC latency, iceoryx against a Unix socket"};
  int samples = 20000;
  int frame_samples = 2000;
  int warmup = 50;
  bool json = false;
  bool no_roudi = false;
  bool no_pin = false;
  app.add_option("--samples", samples, "LocalizationSnapshot messages per transport")
      ->check(CLI::Range(10, 10'000'000));
  app.add_option("--frame-samples", frame_samples, "StereoFrame messages per transport")
      ->check(CLI::Range(10, 1'000'000));
  app.add_option("--warmup", warmup, "messages discarded at the start of each case")
      ->check(CLI::Range(0, 100000));
  app.add_flag("--json", json, "print one JSON object instead of the table");
  app.add_flag("--no-roudi", no_roudi, "use the RouDi already running instead of starting one");
  app.add_flag("--no-pin", no_pin, "do not pin sender and receiver to separate CPUs");
  CLI11_PARSE(app, argc, argv);
  const bool pin = !no_pin && sysconf(_SC_NPROCESSORS_ONLN) >= 2;

  try {
    std::unique_ptr<RoudiProcess> roudi;
    if (!no_roudi) {
      RoudiOptions options;
      options.log_file = "/tmp/homeward-ipc-bench-roudi.log";
      roudi = std::make_unique<RoudiProcess>(options);
    }
    Row iceoryx;
    Row poll;
    Row sock;
    const auto progress = [json](const char* what) {
      if (!json) {
        std::fprintf(stderr, "measuring %s...\n", what);
      }
    };
    progress("iceoryx WaitSet");
    iceoryx.snapshot = measure<LocalizationSnapshot>(Transport::kIceoryxWaitSet, kPingSnapshot,
                                                     samples, warmup, pin);
    iceoryx.frame =
        measure<StereoFrame>(Transport::kIceoryxWaitSet, kPingFrame, frame_samples, warmup, pin);
    progress("iceoryx polling");
    poll.snapshot =
        measure<LocalizationSnapshot>(Transport::kIceoryxPoll, kPingSnapshot, samples, warmup, pin);
    poll.frame =
        measure<StereoFrame>(Transport::kIceoryxPoll, kPingFrame, frame_samples, warmup, pin);
    progress("Unix socket");
    sock.snapshot =
        measure<LocalizationSnapshot>(Transport::kSocket, kPingSnapshot, samples, warmup, pin);
    sock.frame = measure<StereoFrame>(Transport::kSocket, kPingFrame, frame_samples, warmup, pin);

    if (json) {
      std::printf("{");
      print_json_row("iceoryx", iceoryx, false);
      print_json_row("iceoryx_poll", poll, false);
      print_json_row("socket", sock, true);
      std::printf("}\n");
      return 0;
    }
    const std::size_t frame_bytes = kFrameHeaderBytes + 2u * kFrameWidth * kFrameHeight;
    std::printf(
        "one-way latency, microseconds (%d snapshots of %zu B, %d stereo frames of %ux%u, "
        "%zu B on a socket; %s)\n",
        samples, sizeof(LocalizationSnapshot), frame_samples, kFrameWidth, kFrameHeight,
        frame_bytes, pin ? "sender and receiver pinned to CPUs 0 and 1" : "not pinned");
    std::printf("%-22s %-22s %10s %10s %10s\n", "transport", "message", "p50", "p99", "max");
    const auto line = [](const char* t, const char* m, const Percentiles& p) {
      std::printf("%-22s %-22s %10.1f %10.1f %10.1f\n", t, m, p.p50_us, p.p99_us, p.max_us);
    };
    line("iceoryx WaitSet", "LocalizationSnapshot", iceoryx.snapshot);
    line("iceoryx WaitSet", "StereoFrame", iceoryx.frame);
    line("iceoryx polling", "LocalizationSnapshot", poll.snapshot);
    line("iceoryx polling", "StereoFrame", poll.frame);
    line("Unix socket", "LocalizationSnapshot", sock.snapshot);
    line("Unix socket", "StereoFrame", sock.frame);
    std::printf("StereoFrame median, socket / iceoryx: %.1fx with WaitSet, %.1fx polling\n",
                sock.frame.p50_us / iceoryx.frame.p50_us, sock.frame.p50_us / poll.frame.p50_us);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-ipc-bench: %s\n", e.what());
    return 1;
  }
}
