#pragma once
// The camera process's boundary: a drivers::StereoSource read straight into an
// ipc::StereoFrame (in practice the chunk loaned from iceoryx), its capture written into the
// frame's header and its StereoCamera model into the frame's calibration. The one place where
// a source's pair becomes homeward's message: homeward-camera publishes it, homeward-replay
// and the tests read datasets through it.

#include "homeward/drivers/camera/stereo_source.hpp"
#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::camera {

/// The next pair of source into frame; false at the source's end or on its error (error()).
bool read_frame(drivers::StereoSource& source, ipc::StereoFrame& frame);

}  // namespace homeward::camera
