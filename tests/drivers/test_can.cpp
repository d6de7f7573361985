// CAN transports on real sockets: the userspace bus between processes, SocketCAN where the
// kernel has it, candump logs that can-utils reads.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/can/can_transport.hpp"
#include "homeward/drivers/can/socketcan_transport.hpp"
#include "homeward/drivers/can/userspace_can_bus.hpp"

namespace homeward {
namespace {

using namespace drivers;

std::string bus_path(const char* name) {
  return ::testing::TempDir() + "homeward-" + name + "-" + std::to_string(getpid()) + ".sock";
}

can_frame make_frame(uint32_t id, uint8_t dlc, uint8_t seed) {
  can_frame f{};
  f.can_id = id | CAN_EFF_FLAG;
  f.can_dlc = dlc;
  for (uint8_t i = 0; i < dlc; ++i) {
    f.data[i] = static_cast<uint8_t>(seed + i);
  }
  return f;
}

TEST(UserspaceCanBus, FramesReachEveryOtherClientButNotTheSender) {
  UserspaceCanHub hub(bus_path("bus1"));
  auto a = open_can_transport("ucan:" + hub.path());
  auto b = open_can_transport("ucan:" + hub.path());
  auto c = open_can_transport("ucan:" + hub.path());
  for (int i = 0; i < 100 && hub.clients() < 3; ++i) {
    usleep(1000);
  }
  ASSERT_EQ(hub.clients(), 3);
  const can_frame sent = make_frame(0x1801550A, 8, 7);
  ASSERT_TRUE(a->send(sent));
  can_frame got{};
  ASSERT_EQ(b->receive(got, 1000), 1);
  EXPECT_EQ(std::memcmp(&got, &sent, sizeof(got)), 0);
  ASSERT_EQ(c->receive(got, 1000), 1);
  EXPECT_EQ(got.can_id, sent.can_id);
  EXPECT_EQ(a->receive(got, 50), 0) << "vcan semantics: the sender does not hear itself";
}

TEST(UserspaceCanBus, CarriesFramesBetweenProcessesInOrder) {
  UserspaceCanHub hub(bus_path("bus2"));
  auto rx = open_can_transport("ucan:" + hub.path());
  const pid_t child = fork();
  if (child == 0) {
    auto tx = open_can_transport("ucan:" + hub.path());
    usleep(20000);
    for (uint32_t i = 0; i < 1000; ++i) {
      while (!tx->send(make_frame(i, static_cast<uint8_t>(i % 9), static_cast<uint8_t>(i)))) {
        usleep(100);
      }
      if (i % 50 == 0) {
        usleep(1000);  // let the receiver drain, as a real bus's bit rate would
      }
    }
    usleep(50000);
    _exit(0);
  }
  uint32_t expected = 0;
  uint32_t wrong = 0;
  const int64_t deadline = monotonic_now_ns() + 10 * kNsPerSecond;
  while (expected < 1000 && monotonic_now_ns() < deadline) {
    can_frame f{};
    if (rx->receive(f, 100) == 1) {
      const uint32_t id = f.can_id & CAN_EFF_MASK;
      if (id != expected || f.can_dlc != id % 9 || (f.can_dlc > 0 && f.data[0] != (id & 0xFF))) {
        ++wrong;
      }
      expected = id + 1;
    }
  }
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_EQ(expected, 1000u);
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(hub.frames_forwarded(), 1000u);
}

TEST(UserspaceCanBus, MalformedRecordsAreDroppedAndCounted) {
  UserspaceCanHub hub(bus_path("bus3"));
  auto rx = open_can_transport("ucan:" + hub.path());
  auto tx = open_can_transport("ucan:" + hub.path());
  can_frame bad = make_frame(1, 8, 0);
  bad.can_dlc = 12;  // more than classic CAN's 8 bytes
  tx->send(bad);
  tx->send(make_frame(2, 1, 0));
  can_frame got{};
  ASSERT_EQ(rx->receive(got, 1000), 1);
  EXPECT_EQ(got.can_id & CAN_EFF_MASK, 2u);
  EXPECT_EQ(hub.frames_malformed(), 1u);
}

TEST(UserspaceCanBus, NoHubIsAClearError) {
  try {
    open_can_transport("ucan:/tmp/homeward-no-such-bus.sock");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no userspace CAN hub"), std::string::npos);
  }
  EXPECT_THROW(open_can_transport("/dev/can0"), std::runtime_error);
}

TEST(SocketCan, SendsAndReceivesOnVcanWhereTheKernelHasIt) {
  if (!socketcan_available()) {
    GTEST_SKIP() << "skipped: this kernel has no AF_CAN (the userspace bus covers CAN here)";
  }
  if (std::system("ip link show vcan0 >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "skipped: no vcan0 interface (sudo ip link add vcan0 type vcan; "
                    "sudo ip link set vcan0 up)";
  }
  SocketCanTransport a("vcan0");
  SocketCanTransport b("vcan0");
  const can_frame f = make_frame(0x1004100A, 8, 1);
  ASSERT_TRUE(a.send(f));
  can_frame got{};
  ASSERT_EQ(b.receive(got, 1000), 1);
  EXPECT_EQ(got.can_id, f.can_id);
}

TEST(SocketCan, MissingAfCanIsReportedClearly) {
  if (socketcan_available()) {
    GTEST_SKIP() << "skipped: this kernel has AF_CAN";
  }
  try {
    SocketCanTransport t("can0");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no AF_CAN"), std::string::npos) << e.what();
  }
}

TEST(CandumpLog, MatchesCandumpsFormatAndLog2longReadsIt) {
  const std::string line = candump_line(make_frame(0x1801550A, 8, 0xd0), 1700000000123456, "can0");
  EXPECT_EQ(line, "(1700000000.123456) can0 1801550A#D0D1D2D3D4D5D6D7");
  can_frame std_frame{};
  std_frame.can_id = 0x7E;
  std_frame.can_dlc = 0;
  EXPECT_EQ(candump_line(std_frame, 5, "vcan1"), "(0.000005) vcan1 07E#");
  if (std::system("command -v log2long >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "skipped: log2long (can-utils) is not installed";
  }
  const std::string log = ::testing::TempDir() + "homeward_candump.log";
  const std::string out = ::testing::TempDir() + "homeward_candump.txt";
  std::ofstream(log) << line << "\n";
  ASSERT_EQ(std::system(("log2long < " + log + " > " + out).c_str()), 0);
  std::ifstream in(out);
  std::string decoded;
  std::getline(in, decoded);
  EXPECT_NE(decoded.find("1801550A"), std::string::npos) << decoded;
  EXPECT_NE(decoded.find("[8]"), std::string::npos) << decoded;
  EXPECT_NE(decoded.find("D0 D1 D2 D3 D4 D5 D6 D7"), std::string::npos) << decoded;
}

}  // namespace
}  // namespace homeward
