#include "homeward/camera/frame_from_source.hpp"

#include "homeward/ipc/stereo_camera_msg.hpp"

namespace homeward::camera {

static_assert(drivers::kMaxImageWidth == ipc::StereoFrame::kMaxWidth &&
                  drivers::kMaxImageHeight == ipc::StereoFrame::kMaxHeight,
              "a source may write what a StereoFrame holds, and no more");

bool read_frame(drivers::StereoSource& source, ipc::StereoFrame& frame) {
  const drivers::StereoImageBuffer out{frame.left, frame.right, ipc::StereoFrame::kMaxWidth,
                                       ipc::StereoFrame::kMaxHeight};
  drivers::StereoCapture capture;
  if (!source.next(out, capture)) {
    return false;
  }
  frame.version = ipc::StereoFrame::kVersion;
  frame.width = capture.width;
  frame.height = capture.height;
  frame.exposure_us = capture.exposure_us;
  frame.sequence = capture.sequence;
  frame.t_ns = capture.t_ns;
  frame.calibration = ipc::to_msg(capture.camera);
  return true;
}

}  // namespace homeward::camera
