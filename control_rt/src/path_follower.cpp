#include "homeward/control_rt/path_follower.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>

namespace homeward::control {

const char* to_string(SpeedLimit limit) {
  switch (limit) {
    case SpeedLimit::kCruise:
      return "cruise";
    case SpeedLimit::kLearnedAhead:
      return "learned_ahead";
    case SpeedLimit::kCurve:
      return "curve";
    case SpeedLimit::kArrival:
      return "arrival";
    case SpeedLimit::kLocalization:
      return "localization";
  }
  return "cruise";
}

void PathFollowerConfig::read(const ConfigNode& n) {
  n.read("mode", mode);
  n.read("speed_source", speed_source);
  n.read("speed_mps", speed_mps);
  n.read("max_speed_mps", max_speed_mps);
  n.read("min_speed_mps", min_speed_mps);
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
  n.read("curvature_span_m", curvature_span_m);
  n.read("lead_s", lead_s);
  n.read("max_lateral_accel_mps2", max_lateral_accel_mps2);
  n.read("corner_decel_mps2", corner_decel_mps2);
  n.read("integral_time_s", integral_time_s);
  n.read("max_integral_accel_mps2", max_integral_accel_mps2);
  n.read("integral_band_m", integral_band_m);
  n.read("speed_integral_time_s", speed_integral_time_s);
}

void PathFollowerConfig::validate(const ConfigNode& n) const {
  n.require(mode == "paper" || mode == "curvature", "mode", "must be paper or curvature");
  n.require(speed_source == "learn" || speed_source == "fixed", "speed_source",
            "must be learn or fixed");
  n.require(speed_mps > 0.0 && speed_mps <= 20.0, "speed_mps", "must be in (0, 20] m/s");
  n.require(max_speed_mps > 0.0 && max_speed_mps <= 20.0, "max_speed_mps",
            "must be in (0, 20] m/s");
  n.require(min_speed_mps > 0.0 && min_speed_mps <= max_speed_mps, "min_speed_mps",
            "must be in (0, max_speed_mps]");
  // Far from the taught height the map's landmarks are seen at another scale and localization
  // fails; below it, the ground and what stands on it are nearer than the route cleared.
  n.require(
      std::isfinite(altitude_offset_m) && altitude_offset_m >= -10.0 && altitude_offset_m <= 50.0,
      "altitude_offset_m", "must be in [-10, 50] m from the taught path");
  n.require(zeta_theta > 0.0 && tau_theta > 0.0, "tau_theta", "gains must be > 0");
  n.require(zeta_z > 0.0 && tau_z > 0.0, "tau_z", "gains must be > 0");
  n.require(tau_psi > 0.0, "tau_psi", "must be > 0");
  n.require(max_tilt_rad > 0.0 && max_tilt_rad < 1.2, "max_tilt_rad", "must be in (0, 1.2) rad");
  n.require(max_climb_rate_mps > 0.0, "max_climb_rate_mps", "must be > 0");
  n.require(max_yaw_rate_rad_s > 0.0, "max_yaw_rate_rad_s", "must be > 0");
  n.require(arrival_decel_mps2 > 0.0, "arrival_decel_mps2", "must be > 0");
  n.require(curvature_span_m > 0.0, "curvature_span_m", "must be > 0");
  n.require(lead_s >= 0.0 && lead_s <= 3.0, "lead_s", "must be in [0, 3] s");
  n.require(max_lateral_accel_mps2 > 0.0, "max_lateral_accel_mps2", "must be > 0");
  n.require(corner_decel_mps2 > 0.0, "corner_decel_mps2", "must be > 0");
  n.require(integral_time_s == 0.0 || integral_time_s > tau_theta / (2.0 * zeta_theta),
            "integral_time_s",
            "must be 0 (off) or above tau_theta / (2 zeta_theta), where the PID is stable");
  n.require(max_integral_accel_mps2 >= 0.0, "max_integral_accel_mps2", "must be >= 0");
  n.require(integral_band_m > 0.0, "integral_band_m", "must be > 0");
  n.require(speed_integral_time_s == 0.0 || speed_integral_time_s >= 1.0, "speed_integral_time_s",
            "must be 0 (off) or at least 1 s");
}

namespace {

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }

// The upcoming route, horizontal, as a polyline from the trunk (the origin) through the window's
// vertices, walked by station (arc length); beyond either end it goes straight on.
class PathAhead {
 public:
  explicit PathAhead(const FollowInput& in) {
    points_[0] = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < in.window_count; ++i) {
      const Eigen::Vector2d p = in.window[i].head<2>();
      const double step = (p - points_[count_ - 1]).norm();
      if (step > 1e-3) {
        stations_[count_] = stations_[count_ - 1] + step;
        points_[count_++] = p;
      }
    }
  }
  double length() const { return stations_[count_ - 1]; }

  Eigen::Vector2d point(double s) const {
    std::size_t i = 1;
    while (i + 1 < count_ && stations_[i] < s) {
      ++i;
    }
    const double f = (s - stations_[i - 1]) / (stations_[i] - stations_[i - 1]);
    return points_[i - 1] + f * (points_[i] - points_[i - 1]);
  }
  // t(s): the unit chord from s - h to s + h.
  Eigen::Vector2d tangent(double s, double h) const {
    return (point(s + h) - point(s - h)).normalized();
  }
  // kappa(s): the heading change from t(s - h) to t(s + h) over 2h, positive turning left. The
  // window begins at the trunk, so near it the span is moved ahead (s >= 2h) rather than run
  // over the straight line extrapolated behind it, which would halve a curve's curvature.
  double curvature(double s, double h) const {
    s = std::max(s, 2.0 * h);
    const Eigen::Vector2d a = tangent(s - h, h), b = tangent(s + h, h);
    return std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b)) / (2.0 * h);
  }

 private:
  std::array<Eigen::Vector2d, 17> points_{};
  std::array<double, 17> stations_{};
  std::size_t count_ = 1;
};

}  // namespace

Eigen::Vector2d PathFollower::integral_accel(const FollowInput& in) const {
  const auto& c = config_;
  if (c.integral_time_s <= 0.0) {
    return Eigen::Vector2d::Zero();
  }
  const Eigen::Rotation2Dd C_enu_trunk(in.yaw_enu_rad - wrap_pi(in.psi));
  const double ki = 1.0 / (c.tau_theta * c.tau_theta * c.integral_time_s);
  return C_enu_trunk.inverse() * (ki * integral_enu_);
}

void PathFollower::integrate(const FollowInput& in, const Eigen::Vector2d& e_p_trunk) {
  const auto& c = config_;
  if (c.integral_time_s <= 0.0 || in.dt_s <= 0.0) {
    return;
  }
  const Eigen::Rotation2Dd C_enu_trunk(in.yaw_enu_rad - wrap_pi(in.psi));
  integral_enu_ += (C_enu_trunk * e_p_trunk) * in.dt_s;
  // Clamped, so that it does not wind up beyond the acceleration it may command.
  const double ki = 1.0 / (c.tau_theta * c.tau_theta * c.integral_time_s);
  const double limit = c.max_integral_accel_mps2 / ki;
  if (integral_enu_.norm() > limit) {
    integral_enu_ *= limit / integral_enu_.norm();
  }
}

// The speed PI's integral share, along the reference velocity: Kp / T_i times the integral, Kp
// the velocity term's 2 zeta / tau. Only while cruising: braking for a curve or the arrival,
// the vehicle lags the falling reference by design, and an integral of that would push it on
// past the stop; the integral is held meanwhile and applies again on the next straight.
Eigen::Vector2d PathFollower::speed_integral_accel(const Eigen::Vector3d& v_ref) const {
  const auto& c = config_;
  const double speed = v_ref.head<2>().norm();
  if (c.speed_integral_time_s <= 0.0 || speed < 1e-3 || !cruising_) {
    return Eigen::Vector2d::Zero();
  }
  const double ki = 2.0 * c.zeta_theta / (c.tau_theta * c.speed_integral_time_s);
  return (ki * speed_integral_m_ / speed) * v_ref.head<2>();
}

// Clamped to the acceleration the position integral may command, and held while the tilt
// saturates (the caller's conditional integration).
void PathFollower::integrate_speed(const FollowInput& in, const Eigen::Vector3d& v_ref) {
  const auto& c = config_;
  const double speed = v_ref.head<2>().norm();
  if (c.speed_integral_time_s <= 0.0 || in.dt_s <= 0.0 || speed < 1e-3 || !cruising_) {
    return;
  }
  const double along = in.v_leaf.head<2>().dot(v_ref.head<2>()) / speed;
  speed_integral_m_ += (speed - along) * in.dt_s;
  const double ki = 2.0 * c.zeta_theta / (c.tau_theta * c.speed_integral_time_s);
  const double limit = c.max_integral_accel_mps2 / ki;
  speed_integral_m_ = std::clamp(speed_integral_m_, -limit, limit);
}

FollowOutput PathFollower::commands(const FollowInput& in, const Eigen::Vector3d& p_ref,
                                    const Eigen::Vector3d& v_ref, const Eigen::Vector2d& a_ff) {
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
  out.integral_accel = integral_accel(in) + speed_integral_accel(v_ref);
  out.accel = e_p.head<2>() / (c.tau_theta * c.tau_theta) +
              (2.0 * c.zeta_theta / c.tau_theta) * e_v.head<2>() + a_ff + out.integral_accel;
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
  // Conditional integration (the anti-windup): not while the tilt saturates, and the error
  // integrated no larger than the band.
  const bool tilt_saturated = std::abs(sx) > smax || std::abs(sy) > smax;
  const Eigen::Vector2d e_h = e_p.head<2>();
  const double e_norm = e_h.norm();
  if (!tilt_saturated) {
    integrate(
        in, e_norm > c.integral_band_m ? Eigen::Vector2d(e_h * (c.integral_band_m / e_norm)) : e_h);
    integrate_speed(in, v_ref);
  }
  return out;
}

FollowOutput PathFollower::hold_position(const FollowInput& in, const Eigen::Vector3d& target) {
  cruising_ = false;
  return commands(in, target, Eigen::Vector3d::Zero(), Eigen::Vector2d::Zero());
}

FollowOutput PathFollower::follow(const FollowInput& in) {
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
  SpeedLimit why = SpeedLimit::kCruise;
  const double cruise = cruise_speed(in, p_ref, &why);
  const double arrival = std::sqrt(2.0 * config_.arrival_decel_mps2 * remaining);
  double speed = std::min(cruise, arrival);
  why = arrival < cruise ? SpeedLimit::kArrival : why;
  if (!curvature_) {
    cruising_ = speed >= 0.95 * cruise;
    FollowOutput out = commands(in, p_ref, speed * u, Eigen::Vector2d::Zero());
    out.speed_limit = why;
    return out;
  }
  const PathAhead path(in);
  const double h = config_.curvature_span_m;
  // (1) The speed that every curve ahead allows, decelerating to it at corner_decel_mps2.
  const double station_s = s * u.head<2>().norm();  // the projection's station, horizontal
  // Beyond the distance that brakes the cruise to a stop, no curve can lower the speed: the
  // search ends there (a bounded loop on the real-time thread, however long a segment is).
  const double reach = cruise * cruise / (2.0 * config_.corner_decel_mps2);
  for (double si = station_s; si <= std::min(path.length(), station_s + reach); si += 0.5) {
    const double kappa = std::max(std::abs(path.curvature(si, h)), 1e-6);
    const double v_curve = std::sqrt(config_.max_lateral_accel_mps2 / kappa);
    const double v =
        std::sqrt(v_curve * v_curve + 2.0 * config_.corner_decel_mps2 * (si - station_s));
    if (v < speed) {
      speed = v;
      why = SpeedLimit::kCurve;
    }
  }
  // (2) The tangent and the centripetal acceleration where the vehicle will be when it turns.
  const double lead = station_s + speed * config_.lead_s;
  const Eigen::Vector2d t = path.tangent(lead, h);
  const double kappa = path.curvature(lead, h);
  const Eigen::Vector2d a_ff = speed * speed * kappa * Eigen::Vector2d(-t.y(), t.x());
  Eigen::Vector3d direction;
  direction << u.head<2>().norm() * t, u.z();
  cruising_ = speed >= 0.95 * cruise;
  FollowOutput out = commands(in, p_ref, speed * direction, a_ff);
  out.speed_limit = why;
  return out;
}

// The learned speed profile ahead: each window stretch's speed, reached by braking at
// corner_decel_mps2 from where the vehicle is (v <= sqrt(v_k^2 + 2 a d_k), d_k the distance to
// the stretch's start), within [min_speed_mps, max_speed_mps], and at most speed_mps while
// localization fails. Without a learned speed (a map without vertex times) speed_mps stands.
double PathFollower::cruise_speed(const FollowInput& in, const Eigen::Vector3d& p_ref,
                                  SpeedLimit* why) const {
  SpeedLimit unused;
  SpeedLimit& limit = why != nullptr ? *why : unused;
  limit = SpeedLimit::kCruise;
  if (!learned_speed_) {
    return config_.speed_mps;
  }
  double speed = config_.max_speed_mps;
  bool known = false;
  double d = 0.0;  // to the start of stretch k, along the window
  Eigen::Vector3d from = p_ref;
  for (std::size_t k = 0; k < in.window_count; ++k) {
    if (in.window_speed_mps[k] > 0.0) {
      const double v = std::max(in.window_speed_mps[k], config_.min_speed_mps);
      const double reachable = std::sqrt(v * v + 2.0 * config_.corner_decel_mps2 * d);
      if (reachable < speed) {
        speed = reachable;
        limit = k == 0 ? SpeedLimit::kCruise : SpeedLimit::kLearnedAhead;
      }
      known = true;
    }
    d += (in.window[k] - from).norm();
    from = in.window[k];
  }
  if (!known) {
    limit = SpeedLimit::kCruise;
    return config_.speed_mps;
  }
  speed = std::max(speed, config_.min_speed_mps);
  if (in.localization_failures > 0 && config_.speed_mps < speed) {
    speed = config_.speed_mps;
    limit = SpeedLimit::kLocalization;
  }
  return speed;
}

}  // namespace homeward::control
