#include "homeward/control_rt/path_follower.hpp"

#include <algorithm>
#include <cmath>

namespace homeward::control {

void PathFollowerConfig::read(const ConfigNode& n) {
  n.read("mode", mode);
  n.read("speed_mps", speed_mps);
  n.read("zeta_theta", zeta_theta);
  n.read("tau_theta", tau_theta);
  n.read("zeta_z", zeta_z);
  n.read("tau_z", tau_z);
  n.read("tau_psi", tau_psi);
  n.read("max_tilt_rad", max_tilt_rad);
  n.read("max_climb_rate_mps", max_climb_rate_mps);
  n.read("max_yaw_rate_rad_s", max_yaw_rate_rad_s);
  n.read("altitude_offset_m", altitude_offset_m);
  n.read("arrival_decel_mps2", arrival_decel_mps2);
  n.read("blend_m", blend_m);
  n.read("max_lateral_accel_mps2", max_lateral_accel_mps2);
  n.read("corner_decel_mps2", corner_decel_mps2);
}

void PathFollowerConfig::validate(const ConfigNode& n) const {
  n.require(mode == "paper" || mode == "curvature", "mode", "must be paper or curvature");
  n.require(speed_mps > 0.0 && speed_mps <= 20.0, "speed_mps", "must be in (0, 20] m/s");
  n.require(zeta_theta > 0.0 && tau_theta > 0.0, "tau_theta", "gains must be > 0");
  n.require(zeta_z > 0.0 && tau_z > 0.0, "tau_z", "gains must be > 0");
  n.require(tau_psi > 0.0, "tau_psi", "must be > 0");
  n.require(max_tilt_rad > 0.0 && max_tilt_rad < 1.2, "max_tilt_rad", "must be in (0, 1.2) rad");
  n.require(max_climb_rate_mps > 0.0, "max_climb_rate_mps", "must be > 0");
  n.require(max_yaw_rate_rad_s > 0.0, "max_yaw_rate_rad_s", "must be > 0");
  n.require(arrival_decel_mps2 > 0.0, "arrival_decel_mps2", "must be > 0");
  n.require(blend_m > 0.0, "blend_m", "must be > 0");
  n.require(max_lateral_accel_mps2 > 0.0, "max_lateral_accel_mps2", "must be > 0");
  n.require(corner_decel_mps2 > 0.0, "corner_decel_mps2", "must be > 0");
}

namespace {
double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }
}  // namespace

FollowOutput PathFollower::commands(const FollowInput& in, const Eigen::Vector3d& p_ref,
                                    const Eigen::Vector3d& v_ref,
                                    const Eigen::Vector2d& a_ff) const {
  const auto& c = config_;
  FollowOutput out;
  out.p_ref = p_ref;
  out.v_ref = v_ref;
  out.speed_mps = v_ref.head<2>().norm();
  const Eigen::Vector3d e_p = p_ref - in.p_leaf;
  const Eigen::Vector3d e_v = v_ref - in.v_leaf;
  out.cross_track_m = e_p.norm();
  // Lateral PD on the position and velocity errors, as a second-order system with natural
  // period tau_theta and damping zeta_theta, plus any feed-forward acceleration.
  out.accel = e_p.head<2>() / (c.tau_theta * c.tau_theta) +
              (2.0 * c.zeta_theta / c.tau_theta) * e_v.head<2>() + a_ff;
  const double z_ref = p_ref.z() + c.altitude_offset_m;
  const double climb = (2.0 * c.zeta_z / c.tau_z) * (z_ref - in.p_leaf.z()) +
                       (1.0 / (c.tau_z * c.tau_z)) * (v_ref.z() - in.v_leaf.z());
  const double psi = wrap_pi(in.psi);
  const double yaw_rate = -psi / c.tau_psi;
  // Feedback linearisation: the acceleration in the trunk frame, rotated into the body's
  // heading, gives the tilt (Warren et al. 2019, eq. 10).
  const double g = kGravity;
  const double sx = out.accel.x() / g * std::cos(psi) + out.accel.y() / g * std::sin(psi);
  const double sy = -out.accel.x() / g * std::sin(psi) + out.accel.y() / g * std::cos(psi);
  const double smax = std::sin(c.max_tilt_rad);
  out.saturated = std::abs(sx) > smax || std::abs(sy) > smax ||
                  std::abs(climb) > c.max_climb_rate_mps ||
                  std::abs(yaw_rate) > c.max_yaw_rate_rad_s;
  out.pitch_rad = std::asin(std::clamp(sx, -smax, smax));
  out.roll_rad = -std::asin(std::clamp(sy, -smax, smax));
  out.climb_rate_mps = std::clamp(climb, -c.max_climb_rate_mps, c.max_climb_rate_mps);
  out.yaw_rate_rad_s = std::clamp(yaw_rate, -c.max_yaw_rate_rad_s, c.max_yaw_rate_rad_s);
  return out;
}

FollowOutput PathFollower::hold_position(const FollowInput& in,
                                         const Eigen::Vector3d& target) const {
  return commands(in, target, Eigen::Vector3d::Zero(), Eigen::Vector2d::Zero());
}

FollowOutput PathFollower::follow(const FollowInput& in) const {
  if (in.window_count == 0) {
    return hold_position(in, Eigen::Vector3d::Zero());  // the trunk is the last vertex
  }
  const Eigen::Vector3d n = in.window[0];
  const double length = n.norm();
  if (length < 1e-3) {
    return hold_position(in, n);
  }
  const Eigen::Vector3d u = n / length;
  // p_ref = (p_leaf . u) u, clamped to the segment.
  const double s = std::clamp(in.p_leaf.dot(u), 0.0, length);
  const Eigen::Vector3d p_ref = s * u;

  // Stop at the start of the route: never faster than a constant deceleration allows.
  const double remaining = std::max(0.0, in.distance_to_start_m - s);
  double speed =
      std::min(config_.speed_mps, std::sqrt(2.0 * config_.arrival_decel_mps2 * remaining));
  Eigen::Vector3d direction = u;
  Eigen::Vector2d a_ff = Eigen::Vector2d::Zero();

  if (config_.mode == "curvature" && in.window_count >= 2) {
    const Eigen::Vector3d next = in.window[1] - n;
    const double next_length = next.norm();
    Eigen::Vector2d h1 = u.head<2>();
    Eigen::Vector2d h2 = next.head<2>();
    if (next_length > 1e-3 && h1.norm() > 1e-6 && h2.norm() > 1e-6) {
      h1.normalize();
      h2.normalize();
      const double turn = std::acos(std::clamp(h1.dot(h2), -1.0, 1.0));
      if (turn > 0.05) {
        const double blend = std::min({config_.blend_m, 0.5 * length, 0.5 * next_length});
        const double radius = blend / std::tan(0.5 * std::min(turn, M_PI - 0.05));
        const double v_corner = std::sqrt(config_.max_lateral_accel_mps2 * radius);
        const double to_corner = length - s;
        const double v_allowed =
            std::sqrt(v_corner * v_corner +
                      2.0 * config_.corner_decel_mps2 * std::max(0.0, to_corner - blend));
        speed = std::min(speed, v_allowed);
        if (to_corner < blend) {
          // Inside the fillet: turn the reference direction towards the next segment (half of
          // the fillet lies before the corner) and feed the centripetal acceleration forward.
          const double f = 0.5 * (1.0 - to_corner / blend);
          const Eigen::Vector3d u2 = next / next_length;
          direction = ((1.0 - f) * u + f * u2).normalized();
          const Eigen::Vector2d inward = (h2 - h1).normalized();
          a_ff = (speed * speed / radius) * inward;
        }
      }
    }
  }
  return commands(in, p_ref, speed * direction, a_ff);
}

}  // namespace homeward::control
