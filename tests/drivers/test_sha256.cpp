// SHA-256 against the FIPS 180-4 example vectors (NIST CSRC "Examples with intermediate
// values") and the one-million-'a' vector.

#include <gtest/gtest.h>

#include <string>

#include "hex.hpp"
#include "homeward/drivers/mavlink/sha256.hpp"

namespace homeward {
namespace {

std::string sha_hex(const std::string& s) {
  const auto d = drivers::Sha256::hash(reinterpret_cast<const uint8_t*>(s.data()), s.size());
  return test::to_hex(d.data(), d.size());
}

TEST(Sha256, NistVectors) {
  EXPECT_EQ(sha_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalEqualsOneShot) {
  const std::string msg(300, 'x');
  drivers::Sha256 s;
  for (std::size_t i = 0; i < msg.size(); i += 7) {
    s.update(reinterpret_cast<const uint8_t*>(msg.data()) + i,
             std::min<std::size_t>(7, msg.size() - i));
  }
  const auto a = s.finish();
  const auto b = drivers::Sha256::hash(reinterpret_cast<const uint8_t*>(msg.data()), msg.size());
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace homeward
