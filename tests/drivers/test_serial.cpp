// The termios port on real pseudo-terminal pairs.

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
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

// A listening TCP socket on loopback: the SITL side of `tcp:127.0.0.1:PORT`.
struct TcpListener {
  int fd = -1;
  int port = 0;
  TcpListener() {
    fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    EXPECT_EQ(::listen(fd, 2), 0);
    socklen_t len = sizeof(a);
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~TcpListener() { ::close(fd); }
  std::string device() const { return "tcp:127.0.0.1:" + std::to_string(port); }
};

TEST(SerialPort, CarriesBytesOverATcpStreamAndReconnectsAfterTheServerDrops) {
  TcpListener server;
  drivers::SerialPort port(server.device(), 921600);
  ASSERT_TRUE(port.open()) << port.last_error();
  const int peer = ::accept(server.fd, nullptr, nullptr);
  ASSERT_GE(peer, 0);
  const uint8_t hello[] = {0xFD, 1, 2, 3};
  ASSERT_TRUE(port.write(hello, sizeof(hello), 50));
  uint8_t got[16] = {};
  ASSERT_EQ(::read(peer, got, sizeof(got)), 4);
  EXPECT_EQ(std::memcmp(got, hello, 4), 0);
  ASSERT_EQ(::write(peer, "abc", 3), 3);
  EXPECT_EQ(port.read(got, sizeof(got), 200), 3);

  ::close(peer);  // SITL restarted: the stream ends
  EXPECT_EQ(port.read(got, sizeof(got), 200), -1);
  EXPECT_FALSE(port.is_open());
  EXPECT_EQ(port.stats().disconnects, 1u);
  EXPECT_TRUE(port.ensure_open(10 * kNsPerSecond)) << port.last_error();
  const int again = ::accept(server.fd, nullptr, nullptr);
  EXPECT_GE(again, 0);
  ::close(again);
}

TEST(SerialPort, ATcpDeviceWithNothingListeningOrNoPortIsAClearError) {
  int port_number = 0;
  {
    TcpListener gone;
    port_number = gone.port;
  }
  drivers::SerialPort refused("tcp:127.0.0.1:" + std::to_string(port_number), 921600);
  EXPECT_FALSE(refused.open());
  EXPECT_NE(refused.last_error().find("connect"), std::string::npos) << refused.last_error();
  drivers::SerialPort malformed("tcp:127.0.0.1", 921600);
  EXPECT_FALSE(malformed.open());
  EXPECT_NE(malformed.last_error().find("tcp:HOST:PORT"), std::string::npos);
}

}  // namespace
}  // namespace homeward
