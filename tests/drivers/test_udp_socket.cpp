// The UDP socket the ground link and the bench's loopback links use. What a user would see go
// wrong: two programs (or two missions of a parallel test run) on one port, each reading part
// of the other's datagrams, with no error.

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "homeward/drivers/udp/udp_socket.hpp"

namespace homeward::drivers {
namespace {

TEST(UdpSocket, APortThatIsTakenIsRefusedWithItsAddress) {
  UdpSocket first("127.0.0.1:0");
  const std::string address = "127.0.0.1:" + std::to_string(first.local_port());
  try {
    UdpSocket second(address);
    FAIL() << "a second socket bound " << address;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(address), std::string::npos) << e.what();
  }
}

// Linux hands out a port already taken for port 0 when both sockets ask for SO_REUSEADDR
// (about 70 repeats in 2000 binds on this machine when it was set).
TEST(UdpSocket, EveryAnyPortSocketGetsAPortOfItsOwn) {
  std::vector<std::unique_ptr<UdpSocket>> sockets;
  std::set<uint16_t> ports;
  for (int i = 0; i < 2000; ++i) {
    sockets.push_back(std::make_unique<UdpSocket>("127.0.0.1:0"));
    ports.insert(sockets.back()->local_port());
  }
  EXPECT_EQ(ports.size(), sockets.size());
}

TEST(UdpSocket, APortIsFreeAgainOnceItsSocketIsClosed) {
  uint16_t port = 0;
  {
    UdpSocket first("127.0.0.1:0");
    port = first.local_port();
  }
  EXPECT_NO_THROW(UdpSocket("127.0.0.1:" + std::to_string(port)));
}

TEST(UdpSocket, ADatagramReachesItsPeer) {
  UdpSocket a("127.0.0.1:0");
  UdpSocket b("127.0.0.1:0");
  a.set_peer("127.0.0.1:" + std::to_string(b.local_port()));
  const uint8_t sent[3] = {1, 2, 3};
  ASSERT_TRUE(a.send(sent, sizeof(sent)));
  uint8_t got[16] = {};
  ASSERT_EQ(b.receive(got, sizeof(got), 1000), sizeof(sent));
  EXPECT_EQ(got[2], 3);
}

}  // namespace
}  // namespace homeward::drivers
