#pragma once
// A pixel pattern that differs per pixel, per image and per frame, so a stale, shifted or
// partially written frame is caught.

#include <cstdint>

#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::test {

inline uint8_t left_pixel(uint32_t i, uint64_t seq) { return static_cast<uint8_t>(i * 7 + seq); }
inline uint8_t right_pixel(uint32_t i, uint64_t seq) {
  return static_cast<uint8_t>(i * 13 + 1 + seq * 3);
}

inline void fill_pattern(ipc::StereoFrame& f, uint16_t width, uint16_t height, uint64_t seq) {
  f.width = width;
  f.height = height;
  f.sequence = seq;
  for (uint32_t i = 0; i < f.pixels(); ++i) {
    f.left[i] = left_pixel(i, seq);
    f.right[i] = right_pixel(i, seq);
  }
}

inline bool pattern_ok(const ipc::StereoFrame& f) {
  for (uint32_t i = 0; i < f.pixels(); ++i) {
    if (f.left[i] != left_pixel(i, f.sequence) || f.right[i] != right_pixel(i, f.sequence)) {
      return false;
    }
  }
  return true;
}

}  // namespace homeward::test
