#include "homeward/perception/stereo_reprojection.hpp"

#include <Eigen/Geometry>

#include "homeward/common/so3.hpp"

namespace homeward::perception {

void stereo_reprojection(const double* q, const double* t, const double* p_in,
                         const StereoMeasurement& m, const ipc::StereoCalibration& c, double* r,
                         double* J_q, double* J_t, double* J_p) {
  using RowMajor3x3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  using RowMajor3x4 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
  const Eigen::Vector3d v(q[0], q[1], q[2]);
  const double w = q[3];
  const Eigen::Vector3d p(p_in[0], p_in[1], p_in[2]);
  const Eigen::Vector3d vxp = v.cross(p);
  const Eigen::Vector3d pc =
      p + 2.0 * w * vxp + 2.0 * v.cross(vxp) + Eigen::Vector3d(t[0], t[1], t[2]);
  if (pc.z() <= 1e-3) {
    r[0] = r[1] = r[2] = 1e3;
    if (J_q != nullptr) {
      Eigen::Map<RowMajor3x4>(J_q).setZero();
    }
    if (J_t != nullptr) {
      Eigen::Map<RowMajor3x3>(J_t).setZero();
    }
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
  if (J_q == nullptr && J_t == nullptr && J_p == nullptr) {
    return;
  }
  Eigen::Matrix3d dr_dpc;
  dr_dpc << c.fx * iz, 0.0, -c.fx * pc.x() * iz * iz,  //
      0.0, c.fy * iz, -c.fy * pc.y() * iz * iz,        //
      c.fx * iz, 0.0, -c.fx * xr * iz * iz;
  if (!m.has_right) {
    dr_dpc.row(2).setZero();
  }
  dr_dpc *= s;
  if (J_q != nullptr) {
    Eigen::Matrix<double, 3, 4> dpc_dq;
    dpc_dq.leftCols<3>() = -2.0 * w * so3::hat(p) + 2.0 * v.dot(p) * Eigen::Matrix3d::Identity() +
                           2.0 * v * p.transpose() - 4.0 * p * v.transpose();
    dpc_dq.col(3) = 2.0 * vxp;
    Eigen::Map<RowMajor3x4> jq(J_q);
    jq = dr_dpc * dpc_dq;
  }
  if (J_t != nullptr) {
    Eigen::Map<RowMajor3x3> jt(J_t);
    jt = dr_dpc;
  }
  if (J_p != nullptr) {
    const Eigen::Quaterniond quat(w, v.x(), v.y(), v.z());
    Eigen::Map<RowMajor3x3> jp(J_p);
    jp = dr_dpc * quat.toRotationMatrix();
  }
}

void stereo_reprojection_in_camera(const double* p_cam, const StereoMeasurement& m,
                                   const ipc::StereoCalibration& c, double* r, double* J_p) {
  static constexpr double kIdentity[4] = {0.0, 0.0, 0.0, 1.0};
  static constexpr double kZero[3] = {0.0, 0.0, 0.0};
  stereo_reprojection(kIdentity, kZero, p_cam, m, c, r, nullptr, nullptr, J_p);
}

}  // namespace homeward::perception
