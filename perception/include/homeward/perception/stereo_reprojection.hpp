#pragma once
// The stereo measurement model shared by the pose refiner and the bundle adjustment: a point
// p_cam in the rectified left camera's frame projected into the left and right images,
//   u = fx x / z + cx,  v = fy y / z + cy,  u_right = fx (x - b) / z + cx,
// the residual whitened by the pixel sigma, and its analytic Jacobian d r / d p_cam (the
// estimators chain it with their own d p_cam / d state). Evaluating it directly costs a fraction
// of automatic differentiation's dual numbers, which dominated the refinement.

#include <Eigen/Core>

#include "homeward/common/stereo_camera.hpp"

namespace homeward::perception {

struct StereoMeasurement {
  double u = 0.0, v = 0.0, u_right = 0.0;  // pixels in the left and right images
  double sigma_px = 1.0;
  bool has_right = true;  // false: the right coordinate's residual is zero
};

/// Residual r (3) = (predicted - measured) / sigma and, when J_p is not null, the row-major
/// 3x3 Jacobian d r / d p_cam. A point behind the camera gives a residual of 1e3 per coordinate
/// and a zero Jacobian.
void stereo_reprojection(const double* p_cam, const StereoMeasurement& m, const StereoCamera& c,
                         double* r, double* J_p);

}  // namespace homeward::perception
