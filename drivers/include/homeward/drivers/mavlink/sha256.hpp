#pragma once
// SHA-256 (FIPS 180-4), incremental and allocation-free, for MAVLink 2 message signing. Written
// here rather than taken from a crypto library so the I/O threads can sign every frame without
// allocating; checked against the NIST example vectors in the tests.

#include <array>
#include <cstddef>
#include <cstdint>

namespace homeward::drivers {

class Sha256 {
 public:
  using Digest = std::array<uint8_t, 32>;

  Sha256();
  void update(const uint8_t* data, std::size_t n);
  Digest finish();

  static Digest hash(const uint8_t* data, std::size_t n);

 private:
  void compress(const uint8_t* block);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  uint64_t total_bytes_ = 0;
};

}  // namespace homeward::drivers
