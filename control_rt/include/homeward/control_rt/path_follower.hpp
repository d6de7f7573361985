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
// Curvature-aware follower (the paper's future work), for the corners where the paper's law
// overshoots outwards: its velocity reference turns only when the next vertex does, with no
// acceleration to turn by, so the vehicle carries its speed past the turn at up to the tilt
// limit. Along the upcoming window (a polyline from the trunk through its vertices) it takes
//   kappa(s) = (heading(t(s + h)) - heading(t(s - h))) / 2h,  t(s) = chord from s - h to s + h,
// (the path's signed curvature, smoothed over 4h so that 1 m vertex spacing does not make it
// noisy) and
//   (1) limits the speed so that v^2 |kappa| <= max_lateral_accel_mps2 anywhere ahead, reached
//       with at most corner_decel_mps2: v <= sqrt(v_c(s_i)^2 + 2 a_dec (s_i - s));
//   (2) turns the velocity reference along the path's tangent t(s + v tau_lead) and feeds the
//       centripetal acceleration v^2 kappa(s + v tau_lead) forward, tau_lead covering the
//       autopilot's attitude response, so that the turn begins when the vehicle's does.
//
// Integral action (either mode, integral_time_s > 0): the paper's PD leaves a steady offset
// e = a_wind tau_theta^2 in a steady wind. The position error is integrated in a frame that does
// not turn with the trunk (the autopilot's ENU heading: C_enu_trunk = Rz(yaw - psi)), so the
// estimate survives the trunk's changes of heading at corners, and adds
//   a_i = (1 / (tau_theta^2 T_i)) integral(e_p dt),
// a PID whose characteristic polynomial s^3 + (2 zeta / tau) s^2 + s / tau^2 + 1 / (tau^2 T_i)
// is stable for T_i > tau / (2 zeta). Anti-windup: the integral stops while the tilt saturates,
// integrates the error clipped to integral_band_m (a corner's transient is not a wind, and
// winding up on it leaves an offset on the straight after; a wind's offset larger than the band
// is still integrated away, at the band's rate), and its acceleration is clamped to
// max_integral_accel_mps2.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "homeward/common/config.hpp"

namespace homeward::control {

struct PathFollowerConfig {
  std::string mode = "curvature";  // curvature | paper (Warren et al.'s law as printed)
  // The return's speed along the route: "learn", the speed each stretch was learned at (the
  // map's vertex times), at most max_speed_mps and at least min_speed_mps, braking at
  // corner_decel_mps2 to a slower stretch ahead, and no faster than speed_mps while
  // localization fails (dead reckoning drifts with distance: the slower, the less); "fixed",
  // speed_mps everywhere (the paper's 3 m/s). Either way the curves and the arrival slow it.
  std::string speed_source = "learn";
  double speed_mps = 3.0;
  double max_speed_mps = 12.0;
  double min_speed_mps = 1.0;
  double zeta_theta = 0.9;
  double tau_theta = 1.2;  // the paper's 1.6 leaves gusts 0.4 m rms on the straights
  double zeta_z = 0.8;
  double tau_z = 2.0;  // 1.0 oscillated on ArduPilot SITL: its climb rate is slew-limited
  double tau_psi = 1.5;
  double max_tilt_rad = 0.30;
  double max_climb_rate_mps = 1.5;
  double max_yaw_rate_rad_s = 0.6;
  double altitude_offset_m = 0.0;   // fly the return this much above the learned path
  // Slow down to stop at the start of the route. 0.6 took 10 s from 7 m/s; 1.0 brought
  // scenario (a) home sooner and nearer at both speeds (3 m/s: home 0.32 -> 0.27 m; the
  // learn's speed: 0.59 -> 0.25 m, 78 -> 76 s).
  double arrival_decel_mps2 = 1.0;
  // Curvature-aware follower.
  double curvature_span_m = 0.75;  // h: the tangent's half chord
  double lead_s = 0.3;             // tau_lead: how far ahead the turn is fed forward
  double max_lateral_accel_mps2 = 1.5;
  double corner_decel_mps2 = 1.0;
  // Integral action; 0 switches it off (as the paper's law has none).
  double integral_time_s = 8.0;
  double max_integral_accel_mps2 = 1.5;
  double integral_band_m = 0.5;  // the error integrated is clipped to this (a corner's transient)
  // Integral action on the speed along the path (a PI with the velocity term's gain), 0 off:
  // the velocity term alone leaves the drag's and a headwind's share as a steady shortfall
  // (0.6 m/s at 7 m/s on the bench), the position integral above sees only the cross-track.
  double speed_integral_time_s = 4.0;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct FollowInput {
  Eigen::Vector3d p_leaf{0, 0, 0};  // leaf position in the trunk vehicle frame
  Eigen::Vector3d v_leaf{0, 0, 0};  // leaf velocity in the trunk vehicle frame
  double psi = 0.0;                 // leaf yaw in the trunk vehicle frame
  /// Upcoming privileged vertices in the trunk vehicle frame, in order of travel.
  std::array<Eigen::Vector3d, 16> window{};
  /// The speed the learn flew the stretch ending at each window vertex (0: unknown).
  std::array<double, 16> window_speed_mps{};
  /// Keyframe localizations failed since the last success: the leaf is VO's dead reckoning.
  uint32_t localization_failures = 0;
  std::size_t window_count = 0;
  double distance_to_start_m = 1e9;
  /// For the integral: the leaf's heading in ENU from the autopilot, and the time since the
  /// last call (0: do not integrate this call).
  double yaw_enu_rad = 0.0;
  double dt_s = 0.0;
};

/// What set the reference speed: the cruise (the learned stretch flown, or the fixed speed), a
/// slower learned stretch ahead braked for, a curve ahead, the arrival at the route's start, or
/// localization failing (no faster than speed_mps).
enum class SpeedLimit : uint8_t { kCruise = 0, kLearnedAhead, kCurve, kArrival, kLocalization };
const char* to_string(SpeedLimit limit);

struct FollowOutput {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  double climb_rate_mps = 0.0;
  Eigen::Vector3d p_ref{0, 0, 0};
  Eigen::Vector3d v_ref{0, 0, 0};
  Eigen::Vector2d accel{0, 0};  // a_x, a_y before saturation, feed-forward and integral included
  Eigen::Vector2d integral_accel{0, 0};  // the integral's share, trunk frame
  double speed_mps = 0.0;                // the reference speed used
  SpeedLimit speed_limit = SpeedLimit::kCruise;
  double cross_track_m = 0.0;  // |p_leaf - p_ref|, perpendicular to the path
  bool saturated = false;
};

class PathFollower {
 public:
  static constexpr double kGravity = 9.80665;
  explicit PathFollower(const PathFollowerConfig& config)
      : config_(config),
        curvature_(config.mode == "curvature"),
        learned_speed_(config.speed_source == "learn") {}
  FollowOutput follow(const FollowInput& in);
  /// The speed to cruise at from p_ref: speed_mps, or the learned speeds ahead within the
  /// configured bounds (speed_source).
  double cruise_speed(const FollowInput& in, const Eigen::Vector3d& p_ref,
                      SpeedLimit* why = nullptr) const;
  /// Hover over a point (HOME_HOVER, and the start vertex when the window is empty).
  FollowOutput hold_position(const FollowInput& in, const Eigen::Vector3d& target);
  /// Forgets the integral (a new return, or after flying on anything but vision).
  void reset() {
    integral_enu_.setZero();
    speed_integral_m_ = 0.0;
  }
  const PathFollowerConfig& config() const { return config_; }
  /// The tilt limit in use: the configured one, or the firmware's ANGLE_MAX where smaller.
  void set_max_tilt(double max_tilt_rad) { config_.max_tilt_rad = max_tilt_rad; }

 private:
  FollowOutput commands(const FollowInput& in, const Eigen::Vector3d& p_ref,
                        const Eigen::Vector3d& v_ref, const Eigen::Vector2d& a_ff);
  /// The integral's acceleration in the trunk frame, and one step of its integration.
  Eigen::Vector2d integral_accel(const FollowInput& in) const;
  void integrate(const FollowInput& in, const Eigen::Vector2d& e_p_trunk);
  Eigen::Vector2d speed_integral_accel(const Eigen::Vector3d& v_ref) const;
  void integrate_speed(const FollowInput& in, const Eigen::Vector3d& v_ref);
  PathFollowerConfig config_;
  bool curvature_;      // the configured mode, judged once rather than every cycle
  bool learned_speed_;  // speed_source learn
  Eigen::Vector2d integral_enu_{0.0, 0.0};  // integral of the horizontal position error, m s
  double speed_integral_m_ = 0.0;           // integral of the along-path speed error, m
  bool cruising_ = false;  // this cycle's reference is the cruise speed (not braking)
};

}  // namespace homeward::control
