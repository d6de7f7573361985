#pragma once
// The stereo model on the wire and back: a StereoFrame carries the calibration of its rectified
// pair, its own width and height the size; the estimators take homeward::StereoCamera.

#include "homeward/common/stereo_camera.hpp"
#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::ipc {

inline StereoCalibration to_msg(const StereoCamera& camera) {
  return StereoCalibration{camera.fx, camera.fy, camera.cx, camera.cy, camera.baseline_m};
}

/// The model of the pair in frame (its calibration at its size).
inline StereoCamera stereo_camera(const StereoFrame& frame) {
  const StereoCalibration& c = frame.calibration;
  return StereoCamera{c.fx, c.fy, c.cx, c.cy, c.baseline_m, frame.width, frame.height};
}

}  // namespace homeward::ipc
