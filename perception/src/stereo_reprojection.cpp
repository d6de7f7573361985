#include "homeward/perception/stereo_reprojection.hpp"

namespace homeward::perception {

void stereo_reprojection(const double* p_cam, const StereoMeasurement& m, const StereoCamera& c,
                         double* r, double* J_p) {
  using RowMajor3x3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  const Eigen::Vector3d pc(p_cam[0], p_cam[1], p_cam[2]);
  if (pc.z() <= 1e-3) {
    r[0] = r[1] = r[2] = 1e3;
    if (J_p != nullptr) {
      Eigen::Map<RowMajor3x3>(J_p).setZero();
    }
    return;
  }
  const double iz = 1.0 / pc.z();
  const double s = 1.0 / m.sigma_px;
  const double xr = pc.x() - c.baseline_m;
  r[0] = (c.fx * pc.x() * iz + c.cx - m.u) * s;
  r[1] = (c.fy * pc.y() * iz + c.cy - m.v) * s;
  r[2] = m.has_right ? (c.fx * xr * iz + c.cx - m.u_right) * s : 0.0;
  if (J_p == nullptr) {
    return;
  }
  Eigen::Map<RowMajor3x3> J(J_p);
  J << c.fx * iz, 0.0, -c.fx * pc.x() * iz * iz,  //
      0.0, c.fy * iz, -c.fy * pc.y() * iz * iz,   //
      c.fx * iz, 0.0, -c.fx * xr * iz * iz;
  if (!m.has_right) {
    J.row(2).setZero();
  }
  J *= s;
}

}  // namespace homeward::perception
