// The other process of the IPC tests: publishes through RouDi what the test process receives.
//   homeward-ipc-test-peer snapshots SERVICE COUNT   publish COUNT snapshots, numbered from 0
//   homeward-ipc-test-peer frame SERVICE             publish one 672x376 StereoFrame with a pattern
// It waits for the test's subscriber before publishing, and stays until the subscriber has gone
// so that nothing it published is torn down before it was read. Exit code 0 on success.

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/runtime.hpp"
#include "test_patterns.hpp"

using namespace homeward;

namespace {

constexpr int64_t kTimeoutNs = 20 * kNsPerSecond;

template <class T>
int wait_until_unsubscribed(ipc::Publisher<T>& publisher) {
  const int64_t deadline = monotonic_now_ns() + kTimeoutNs;
  while (publisher.has_subscribers()) {
    if (monotonic_now_ns() > deadline) {
      std::fprintf(stderr, "peer: subscriber still there after the timeout\n");
      return 3;
    }
    usleep(1000);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s snapshots SERVICE COUNT | frame SERVICE\n", argv[0]);
    return 64;
  }
  const std::string mode = argv[1];
  const std::string service = argv[2];
  ipc::init_runtime("homeward-ipc-test-peer-" + std::to_string(getpid()));

  if (mode == "snapshots" && argc == 4) {
    const long count = std::atol(argv[3]);
    ipc::Publisher<ipc::LocalizationSnapshot> publisher(
        ipc::Topic{service.c_str(), "peer", "LocalizationSnapshot"},
        ipc::PublisherOptions{.history = 0, .wait_for_slow_subscribers = true});
    if (!publisher.wait_for_subscribers(kTimeoutNs)) {
      std::fprintf(stderr, "peer: no subscriber\n");
      return 2;
    }
    for (long i = 0; i < count; ++i) {
      while (!publisher.publish([i](ipc::LocalizationSnapshot& s) {
        s.sequence = static_cast<uint64_t>(i);
        s.trunk_vertex_id = static_cast<uint64_t>(i) * 3;
        s.publish_t_ns = monotonic_now_ns();
      })) {
        usleep(100);  // every chunk in flight: wait for the reader
      }
    }
    return wait_until_unsubscribed(publisher);
  }
  if (mode == "frame") {
    ipc::Publisher<ipc::StereoFrame> publisher(ipc::Topic{service.c_str(), "peer", "StereoFrame"});
    if (!publisher.wait_for_subscribers(kTimeoutNs)) {
      std::fprintf(stderr, "peer: no subscriber\n");
      return 2;
    }
    if (!publisher.publish([](ipc::StereoFrame& f) { test::fill_pattern(f, 672, 376, 42); })) {
      return 4;
    }
    return wait_until_unsubscribed(publisher);
  }
  std::fprintf(stderr, "peer: unknown mode %s\n", mode.c_str());
  return 64;
}
