// iceoryx through a real RouDi and real processes: nothing lost or reordered between two
// processes, and a stereo frame read in place, in shared memory, without a copy.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/roudi_process.hpp"
#include "homeward/ipc/runtime.hpp"
#include "homeward/ipc/subscriber.hpp"
#include "roudi_fixture.hpp"
#include "test_patterns.hpp"

namespace homeward {
namespace {

class RoudiIpc : public test::RoudiTest {};

pid_t spawn_peer(const std::vector<std::string>& args) {
  std::vector<std::string> all = {HOMEWARD_TEST_PEER};
  all.insert(all.end(), args.begin(), args.end());
  return test::spawn_process(all);
}

int wait_peer(pid_t pid, int64_t timeout_ns) { return test::wait_process(pid, timeout_ns); }

// True if p lies in a shared-memory mapping (/dev/shm) of this process: the chunk is read where
// the publisher wrote it, not from a private copy.
bool in_shared_memory(const void* p) {
  const auto addr = reinterpret_cast<uintptr_t>(p);
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    std::istringstream in(line);
    std::string range, perms, offset, dev, inode, path;
    in >> range >> perms >> offset >> dev >> inode >> path;
    const auto dash = range.find('-');
    const uintptr_t lo = std::stoull(range.substr(0, dash), nullptr, 16);
    const uintptr_t hi = std::stoull(range.substr(dash + 1), nullptr, 16);
    if (addr >= lo && addr < hi) {
      return path.rfind("/dev/shm/", 0) == 0;
    }
  }
  return false;
}

TEST_F(RoudiIpc, TenThousandSnapshotsArriveInOrderFromAnotherProcess) {
  constexpr uint64_t kCount = 10000;
  const std::string service = "homeward-test-" + std::to_string(getpid());
  uint64_t expected = 0;
  uint64_t out_of_order = 0;
  pid_t peer = -1;
  {
    ipc::Subscriber<ipc::LocalizationSnapshot> sub(
        ipc::Topic{service.c_str(), "peer", "LocalizationSnapshot"},
        ipc::SubscriberOptions{.queue_capacity = 256, .block_publisher_when_full = true});
    peer = spawn_peer({"snapshots", service, std::to_string(kCount)});
    ASSERT_GT(peer, 0);
    ASSERT_TRUE(sub.wait_for_subscription(10 * kNsPerSecond));
    const int64_t deadline = monotonic_now_ns() + 60 * kNsPerSecond;
    while (expected < kCount && monotonic_now_ns() < deadline) {
      const bool got = sub.take([&](const ipc::LocalizationSnapshot& s) {
        if (s.sequence != expected || s.trunk_vertex_id != s.sequence * 3) {
          ++out_of_order;
        }
        expected = s.sequence + 1;
      });
      if (!got) {
        usleep(50);
      }
    }
    EXPECT_FALSE(sub.missed_data());
    EXPECT_EQ(sub.rejected(), 0u);
    EXPECT_EQ(sub.received(), kCount);
  }
  EXPECT_EQ(expected, kCount);
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(wait_peer(peer, 30 * kNsPerSecond), 0);
}

TEST_F(RoudiIpc, StereoFrameIsReadInPlaceWithoutACopy) {
  const std::string service = "homeward-test-frame-" + std::to_string(getpid());
  const ipc::Topic topic{service.c_str(), "local", "StereoFrame"};
  ipc::Publisher<ipc::StereoFrame> pub(topic);
  ipc::Subscriber<ipc::StereoFrame> sub(topic, ipc::SubscriberOptions{.queue_capacity = 2});
  ASSERT_TRUE(pub.wait_for_subscribers(10 * kNsPerSecond));

  const void* written = nullptr;
  ASSERT_TRUE(pub.publish([&written](ipc::StereoFrame& f) {
    written = &f;
    test::fill_pattern(f, 672, 376, 7);
  }));
  const void* read = nullptr;
  bool pattern = false;
  const int64_t deadline = monotonic_now_ns() + 5 * kNsPerSecond;
  while (read == nullptr && monotonic_now_ns() < deadline) {
    sub.take([&](const ipc::StereoFrame& f) {
      read = &f;
      pattern = f.width == 672 && f.height == 376 && test::pattern_ok(f);
    });
  }
  // Same process, same mapping: the subscriber sees the very bytes the publisher wrote.
  EXPECT_EQ(read, written);
  EXPECT_TRUE(pattern);
  EXPECT_TRUE(in_shared_memory(read));
}

TEST_F(RoudiIpc, StereoFrameFromAnotherProcessIsReadFromSharedMemory) {
  const std::string service = "homeward-test-xframe-" + std::to_string(getpid());
  pid_t peer = -1;
  bool got = false;
  {
    ipc::Subscriber<ipc::StereoFrame> sub(ipc::Topic{service.c_str(), "peer", "StereoFrame"},
                                          ipc::SubscriberOptions{.queue_capacity = 2});
    peer = spawn_peer({"frame", service});
    ASSERT_GT(peer, 0);
    ASSERT_TRUE(sub.wait_for_subscription(10 * kNsPerSecond));
    const int64_t deadline = monotonic_now_ns() + 20 * kNsPerSecond;
    while (!got && monotonic_now_ns() < deadline) {
      sub.take([&](const ipc::StereoFrame& f) {
        got = true;
        EXPECT_EQ(f.width, 672);
        EXPECT_EQ(f.height, 376);
        EXPECT_EQ(f.sequence, 42u);
        EXPECT_TRUE(test::pattern_ok(f));
        EXPECT_TRUE(in_shared_memory(&f));
      });
      usleep(100);
    }
  }
  EXPECT_TRUE(got);
  EXPECT_EQ(wait_peer(peer, 30 * kNsPerSecond), 0);
}

TEST_F(RoudiIpc, LatestValueReadingSkipsToTheNewest) {
  const std::string service = "homeward-test-latest-" + std::to_string(getpid());
  const ipc::Topic topic{service.c_str(), "local", "VehicleState"};
  ipc::Publisher<ipc::VehicleState> pub(topic);
  ipc::Subscriber<ipc::VehicleState> sub(topic, ipc::SubscriberOptions{.queue_capacity = 8});
  ASSERT_TRUE(pub.wait_for_subscribers(10 * kNsPerSecond));
  for (int i = 1; i <= 5; ++i) {
    ipc::VehicleState s;
    s.t_ns = i;
    ASSERT_TRUE(pub.publish_copy(s));
  }
  ipc::VehicleState latest;
  ASSERT_TRUE(sub.take_latest(latest));
  EXPECT_EQ(latest.t_ns, 5);
  EXPECT_FALSE(sub.take_latest(latest));
  EXPECT_EQ(sub.received(), 5u);
}

}  // namespace
}  // namespace homeward
