#pragma once
// The bundle adjustment's measurement: a landmark p (in the window's first frame) seen by a
// keyframe whose pose is the unit quaternion q = (x, y, z, w) and translation t, so that
// p_cam = R(q) p + t, projected into the rectified left and right images. The residual is
// whitened by the pixel sigma; the Jacobians are analytic: with v = (x, y, z) and Eigen's
// rotation R(q) p = p + 2w (v x p) + 2 v x (v x p),
//   d p_cam / d w = 2 (v x p),
//   d p_cam / d v = -2w [p]x + 2 (v . p) I + 2 v p^T - 4 p v^T,
//   d p_cam / d t = I,   d p_cam / d p = R(q),
// chained with the pinhole's d(u, v, u_right) / d p_cam. Evaluating them directly costs a
// fraction of automatic differentiation's dual numbers, which dominated the refinement.

#include <Eigen/Core>

#include "homeward/ipc/stereo_frame.hpp"

namespace homeward::perception {

struct StereoMeasurement {
  double u = 0.0, v = 0.0, u_right = 0.0;  // pixels in the left and right images
  double sigma_px = 1.0;
  bool has_right = true;  // false: the right coordinate's residual is zero
};

/// Residual r (3) and, where the pointers are not null, the row-major Jacobians with respect to
/// q (3x4, columns x, y, z, w), t (3x3) and p (3x3). A point behind the camera gives a
/// residual of 1e3 per coordinate and zero Jacobians.
void stereo_reprojection(const double* q, const double* t, const double* p,
                         const StereoMeasurement& m, const ipc::StereoCalibration& c, double* r,
                         double* J_q, double* J_t, double* J_p);

/// The same for a point already in the camera frame (the identity pose): r and d r / d p_cam,
/// as the fixed first keyframe and the single-pose refinement use it.
void stereo_reprojection_in_camera(const double* p_cam, const StereoMeasurement& m,
                                   const ipc::StereoCalibration& c, double* r, double* J_p);

}  // namespace homeward::perception
