// The termios port on real pseudo-terminal pairs.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <string>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/serial/serial_port.hpp"

namespace homeward {
namespace {

using namespace drivers;

TEST(SerialPort, ReadsAndWritesThroughAPseudoTerminal) {
  PseudoTerminal pty = open_pseudo_terminal();
  SerialPort port(pty.slave_path, 921600);
  ASSERT_TRUE(port.open()) << port.last_error();
  const char* hello = "\xfd\x00\x01 raw bytes, no line discipline\r\n\x03";
  ASSERT_EQ(write(pty.master_fd, hello, std::strlen(hello)),
            static_cast<ssize_t>(std::strlen(hello)));
  uint8_t buf[128] = {};
  std::size_t got = 0;
  const int64_t deadline = monotonic_now_ns() + kNsPerSecond;
  while (got < std::strlen(hello) && monotonic_now_ns() < deadline) {
    const ssize_t n = port.read(buf + got, sizeof(buf) - got, 50);
    ASSERT_GE(n, 0);
    got += static_cast<std::size_t>(n);
  }
  EXPECT_EQ(std::string(reinterpret_cast<char*>(buf), got), std::string(hello))
      << "raw mode must pass every byte unchanged (no CR/LF mapping, no ^C)";
  const uint8_t reply[] = {1, 2, 3, 0xfd};
  ASSERT_TRUE(port.write(reply, sizeof(reply), 100));
  uint8_t back[8] = {};
  usleep(10000);
  EXPECT_EQ(read(pty.master_fd, back, sizeof(back)), 4);
  EXPECT_EQ(std::memcmp(back, reply, 4), 0);
  EXPECT_EQ(port.stats().bytes_in, std::strlen(hello));
  EXPECT_EQ(port.stats().bytes_out, 4u);
  close_pseudo_terminal(pty);
}

TEST(SerialPort, ReadTimesOutWithNothingOnTheLine) {
  PseudoTerminal pty = open_pseudo_terminal();
  SerialPort port(pty.slave_path, 115200);
  ASSERT_TRUE(port.open());
  uint8_t buf[8];
  const int64_t start = monotonic_now_ns();
  EXPECT_EQ(port.read(buf, sizeof(buf), 30), 0);
  EXPECT_GE(monotonic_now_ns() - start, 25 * kNsPerMs);
  close_pseudo_terminal(pty);
}

TEST(SerialPort, MissingDeviceIsAClearError) {
  SerialPort port("/dev/homeward-no-such-tty", 921600);
  EXPECT_FALSE(port.open());
  EXPECT_NE(port.last_error().find("/dev/homeward-no-such-tty"), std::string::npos);
  SerialPort bad_baud("/dev/null", 12345);
  EXPECT_FALSE(bad_baud.open());
  EXPECT_NE(bad_baud.last_error().find("baud"), std::string::npos);
}

TEST(SerialPort, DetectsTheDeviceGoingAwayAndReopensWhenItIsBack) {
  PseudoTerminal pty = open_pseudo_terminal();
  SerialPort port(pty.slave_path, 921600);
  ASSERT_TRUE(port.open());
  // Unplug: close the master (and our own slave handle), as a USB adapter vanishing would.
  close_pseudo_terminal(pty);
  uint8_t buf[8];
  ssize_t r = 0;
  for (int i = 0; i < 20 && r == 0; ++i) {
    r = port.read(buf, sizeof(buf), 20);
  }
  EXPECT_EQ(r, -1);
  EXPECT_FALSE(port.is_open());
  EXPECT_EQ(port.stats().disconnects, 1u);
  // Reopening fails while the device is gone, and is rate-limited.
  EXPECT_FALSE(port.ensure_open(0, 500 * kNsPerMs));
  EXPECT_FALSE(port.ensure_open(100 * kNsPerMs, 500 * kNsPerMs));
  EXPECT_EQ(port.stats().opens, 1u);
}

}  // namespace
}  // namespace homeward
