#pragma once
// The path-following controller of Warren et al. (2019), section IV-C, in the trunk vehicle
// frame (level, z up; see camera_mount.hpp), and beside it a curvature-aware variant (the
// paper's future work). Pure: inputs in, commands out, no time of its own.
//
// Paper follower:
//   n = next privileged vertex in the trunk frame, u = n / |n|
//   p_ref = (p_leaf . u) u, clamped to the segment [0, |n|]
//   v_ref = v_des u
//   a_{x,y} = (1 / tau_theta^2)(p_ref - p) + (2 zeta_theta / tau_theta)(v_ref - v)   (lateral PD)
//   zdot_cmd = (2 zeta_z / tau_z)(z_ref - z) + (1 / tau_z^2)(zdot_ref - zdot)       (as printed)
//   psidot_cmd = -psi / tau_psi
//   theta_cmd = asin(a_x/g cos psi + a_y/g sin psi)
//   phi_cmd = -asin(-a_x/g sin psi + a_y/g cos psi)
// with psi the leaf's yaw in the trunk frame, and every command saturated. (The vertical law is
// the paper's as printed: its second term has units of m/s^3 unless read with tau_z in
// seconds as a pure number, which is how it behaves here: a damping term on the climb rate.)
//
// Curvature-aware follower: the same laws, plus (1) a speed limit before a corner,
// v <= sqrt(a_lat_max R) with R the radius of the fillet that blends the two segments over
// blend_m, reached with at most decel_mps2; (2) inside the blend, a feed-forward centripetal
// acceleration v^2 / R towards the inside of the turn; (3) the reference direction turning
// smoothly from the current segment to the next across the blend.

#include <array>
#include <cstddef>
#include <string>

#include <Eigen/Core>

#include "homeward/common/config.hpp"

namespace homeward::control {

struct PathFollowerConfig {
  std::string mode = "paper";  // paper | curvature
  double speed_mps = 3.0;
  double zeta_theta = 0.9;
  double tau_theta = 1.6;
  double zeta_z = 0.8;
  double tau_z = 2.0;  // 1.0 oscillated on ArduPilot SITL: its climb rate is slew-limited
  double tau_psi = 1.5;
  double max_tilt_rad = 0.30;
  double max_climb_rate_mps = 1.5;
  double max_yaw_rate_rad_s = 0.6;
  double altitude_offset_m = 0.0;   // fly the return this much above the learned path
  double arrival_decel_mps2 = 0.6;  // slow down to stop at the start of the route
  // Curvature-aware follower.
  double blend_m = 4.0;
  double max_lateral_accel_mps2 = 1.5;
  double corner_decel_mps2 = 1.0;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct FollowInput {
  Eigen::Vector3d p_leaf{0, 0, 0};  // leaf position in the trunk vehicle frame
  Eigen::Vector3d v_leaf{0, 0, 0};  // leaf velocity in the trunk vehicle frame
  double psi = 0.0;                 // leaf yaw in the trunk vehicle frame
  /// Upcoming privileged vertices in the trunk vehicle frame, in order of travel.
  std::array<Eigen::Vector3d, 16> window{};
  std::size_t window_count = 0;
  double distance_to_start_m = 1e9;
};

struct FollowOutput {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  double climb_rate_mps = 0.0;
  Eigen::Vector3d p_ref{0, 0, 0};
  Eigen::Vector3d v_ref{0, 0, 0};
  Eigen::Vector2d accel{0, 0};  // a_x, a_y before saturation
  double speed_mps = 0.0;       // the reference speed used
  double cross_track_m = 0.0;   // |p_leaf - p_ref|, perpendicular to the path
  bool saturated = false;
};

class PathFollower {
 public:
  static constexpr double kGravity = 9.80665;
  explicit PathFollower(const PathFollowerConfig& config) : config_(config) {}
  FollowOutput follow(const FollowInput& in) const;
  /// Hover over a point (HOME_HOVER, and the start vertex when the window is empty).
  FollowOutput hold_position(const FollowInput& in, const Eigen::Vector3d& target) const;
  const PathFollowerConfig& config() const { return config_; }

 private:
  FollowOutput commands(const FollowInput& in, const Eigen::Vector3d& p_ref,
                        const Eigen::Vector3d& v_ref, const Eigen::Vector2d& a_ff) const;
  PathFollowerConfig config_;
};

}  // namespace homeward::control
