#pragma once
// CRC-16/MCRF4XX ("X.25" in MAVLink's sources): polynomial 0x1021 reflected, init 0xFFFF, no
// final xor; the check value of "123456789" is 0x6F91. MAVLink's frame checksum and the seed of
// each message's CRC_EXTRA (MAVLink developer guide, "Serialization").

#include <cstddef>
#include <cstdint>

namespace homeward::drivers::mavlink {

constexpr uint16_t crc_x25_accumulate(uint8_t byte, uint16_t crc) {
  uint8_t tmp = static_cast<uint8_t>(byte ^ static_cast<uint8_t>(crc & 0xFF));
  tmp = static_cast<uint8_t>(tmp ^ static_cast<uint8_t>(tmp << 4));
  return static_cast<uint16_t>((crc >> 8) ^ (static_cast<uint16_t>(tmp) << 8) ^
                               (static_cast<uint16_t>(tmp) << 3) ^ (tmp >> 4));
}

constexpr uint16_t crc_x25(const uint8_t* data, std::size_t n, uint16_t crc = 0xFFFF) {
  for (std::size_t i = 0; i < n; ++i) {
    crc = crc_x25_accumulate(data[i], crc);
  }
  return crc;
}

constexpr uint16_t crc_x25_string(const char* s, uint16_t crc) {
  for (; *s != '\0'; ++s) {
    crc = crc_x25_accumulate(static_cast<uint8_t>(*s), crc);
  }
  return crc;
}

}  // namespace homeward::drivers::mavlink
