#pragma once
// Hand-made ULog files for the bad-input tests: what a hostile or broken writer could leave.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace homeward::test {

// A hand-made ULog file: the header, then each message as (type, payload).
inline std::string craft_ulog(const std::vector<std::pair<char, std::string>>& messages) {
  std::string b = {'\x55', '\x4c', '\x6f', '\x67', '\x01', '\x12', '\x35', '\x01'};
  b.append(8, '\0');  // start timestamp
  for (const auto& [type, payload] : messages) {
    const uint16_t size = static_cast<uint16_t>(payload.size());
    b.append(reinterpret_cast<const char*>(&size), 2);
    b.push_back(type);
    b += payload;
  }
  return b;
}

inline std::string subscription(uint16_t id, const std::string& name) {
  std::string p(1, '\0');
  p.append(reinterpret_cast<const char*>(&id), 2);
  return p + name;
}

inline std::string data(uint16_t id, const std::string& values) {
  return std::string(reinterpret_cast<const char*>(&id), 2) + values;
}

}  // namespace homeward::test
