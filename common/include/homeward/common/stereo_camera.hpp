#pragma once
// The model of a rectified stereo pair, as the estimators use it: one pinhole camera for both
// eyes (rectification leaves them with the same fx, fy, cx, cy; Hartley and Zisserman 2004,
// sec. 11.12), the right eye baseline_m along the left eye's +x, and the images' size. A
// pixel (u, v) with disparity d = u_left - u_right > 0 lies at depth z = fx * baseline_m / d.
// Camera sources produce it, the estimators take it, and the ipc layer carries it between the
// processes (ipc/stereo_camera_msg.hpp).

namespace homeward {

struct StereoCamera {
  double fx = 0.0;  // focal lengths, pixels
  double fy = 0.0;
  double cx = 0.0;  // principal point, pixels (the centre of the top-left pixel is 0, 0)
  double cy = 0.0;
  double baseline_m = 0.0;
  int width = 0;  // the rectified images' size, pixels
  int height = 0;

  /// The same rig with its images resized to width x height: the intrinsics scale with the
  /// image about pixel centres (x' + 0.5 = (x + 0.5) s), the baseline does not.
  StereoCamera resized(int new_width, int new_height) const {
    const double sx = static_cast<double>(new_width) / width;
    const double sy = static_cast<double>(new_height) / height;
    StereoCamera s = *this;
    s.fx = fx * sx;
    s.fy = fy * sy;
    s.cx = (cx + 0.5) * sx - 0.5;
    s.cy = (cy + 0.5) * sy - 0.5;
    s.width = new_width;
    s.height = new_height;
    return s;
  }
};

}  // namespace homeward
