#pragma once
// A rectified stereo pair, camera to perception (iceoryx, zero-copy). Sized for up to 1280x720;
// a frame of width x height uses the first width * height bytes of each image, rows packed.

#include <cstdint>

namespace homeward::ipc {

/// Pinhole calibration of the rectified pair (both cameras share fx, fy, cx, cy after
/// rectification; the right camera sits baseline_m along the left camera's +x).
struct StereoCalibration {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double baseline_m = 0.0;
};

struct StereoFrame {
  static constexpr uint16_t kVersion = 1;
  static constexpr uint32_t kMaxWidth = 1280;
  static constexpr uint32_t kMaxHeight = 720;
  static constexpr uint32_t kMaxPixels = kMaxWidth * kMaxHeight;

  // User-provided on purpose: iceoryx's Publisher<T>::loan() value-initialises T, which for an
  // aggregate would zero 1.8 MB per frame. This constructor sets the header and leaves the
  // pixels alone; the camera overwrites them anyway.
  StereoFrame() noexcept {}  // NOLINT(modernize-use-equals-default)

  uint16_t version = kVersion;
  uint16_t width = 0;
  uint16_t height = 0;
  uint16_t exposure_us = 0;  // 0 when unknown
  uint32_t reserved = 0;
  uint64_t sequence = 0;
  int64_t t_ns = 0;  // capture time, CLOCK_MONOTONIC
  StereoCalibration calibration;
  alignas(64) uint8_t left[kMaxPixels];
  alignas(64) uint8_t right[kMaxPixels];

  uint32_t pixels() const { return static_cast<uint32_t>(width) * height; }
  bool fits() const {
    return width > 0 && height > 0 && width <= kMaxWidth && height <= kMaxHeight;
  }
};

}  // namespace homeward::ipc
