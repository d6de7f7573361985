#include "homeward/hil/px4_sensors.hpp"

#include <cmath>

#include "homeward/common/euler.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"

namespace homeward::hil {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

Eigen::Vector3d MagneticField::ned() const {
  const double horizontal = strength_gauss * std::cos(inclination_deg * kDegToRad);
  return {horizontal * std::cos(declination_deg * kDegToRad),
          horizontal * std::sin(declination_deg * kDegToRad),
          strength_gauss * std::sin(inclination_deg * kDegToRad)};
}

// The troposphere of the ICAO standard atmosphere: T = 288.15 K - 6.5 K/km h, and
// p = p0 (T / T0)^(g M / (R L)) = 1013.25 hPa (1 - 2.25577e-5 h)^5.25588.
double isa_pressure_hpa(double altitude_msl_m) {
  return 1013.25 * std::pow(1.0 - 2.25577e-5 * altitude_msl_m, 5.25588);
}

double isa_temperature_c(double altitude_msl_m) { return 15.0 - 0.0065 * altitude_msl_m; }

drivers::mavlink::HilSensor hil_sensor_of(const VehicleTruth& truth,
                                          const Eigen::Vector3d& specific_force_flu,
                                          const Site& site, const MagneticField& field,
                                          uint64_t time_usec) {
  using drivers::mavlink::HilSensor;
  const Eigen::Matrix3d C_enu_flu = rotation_from_euler(truth.roll, truth.pitch, truth.yaw);
  const Eigen::Vector3d accel_frd = drivers::flu_to_frd(specific_force_flu);
  const Eigen::Vector3d gyro_frd = drivers::flu_to_frd(truth.rates_flu);
  const Eigen::Vector3d mag_frd =
      drivers::flu_to_frd(C_enu_flu.transpose() * drivers::ned_to_enu(field.ned()));
  const double altitude_msl_m = site.alt0_m + truth.p_enu.z();
  HilSensor s;
  s.time_usec = time_usec;
  s.xacc = static_cast<float>(accel_frd.x());
  s.yacc = static_cast<float>(accel_frd.y());
  s.zacc = static_cast<float>(accel_frd.z());
  s.xgyro = static_cast<float>(gyro_frd.x());
  s.ygyro = static_cast<float>(gyro_frd.y());
  s.zgyro = static_cast<float>(gyro_frd.z());
  s.xmag = static_cast<float>(mag_frd.x());
  s.ymag = static_cast<float>(mag_frd.y());
  s.zmag = static_cast<float>(mag_frd.z());
  s.abs_pressure = static_cast<float>(isa_pressure_hpa(altitude_msl_m));
  s.pressure_alt = static_cast<float>(altitude_msl_m);
  s.temperature = static_cast<float>(isa_temperature_c(altitude_msl_m));
  s.fields_updated = HilSensor::kImuUpdated | HilSensor::kMagUpdated | HilSensor::kBaroUpdated;
  return s;
}

drivers::mavlink::HilGps hil_gps_of(const VehicleTruth& truth, const Site& site, bool fix,
                                    uint64_t time_usec) {
  drivers::mavlink::HilGps g;
  g.time_usec = time_usec;
  if (!fix) {
    g.fix_type = 0;  // no fix: what a receiver reports that has lost its satellites
    g.eph = g.epv = 65535;
    return g;
  }
  enu_to_lat_lon(site, truth.p_enu.x(), truth.p_enu.y(), g.lat, g.lon);
  g.alt = static_cast<int32_t>(std::lround(1000.0 * (site.alt0_m + truth.p_enu.z())));
  const Eigen::Vector3d v_ned = drivers::enu_to_ned(truth.v_enu);
  g.vn = static_cast<int16_t>(std::lround(100.0 * v_ned.x()));
  g.ve = static_cast<int16_t>(std::lround(100.0 * v_ned.y()));
  g.vd = static_cast<int16_t>(std::lround(100.0 * v_ned.z()));
  g.vel = static_cast<uint16_t>(std::lround(100.0 * v_ned.head<2>().norm()));
  g.cog = 65535;
  g.eph = 30;  // cm: a good 3D fix, inside EKF2_REQ_EPH (3 m)
  g.epv = 40;
  g.fix_type = 3;
  g.satellites_visible = 12;  // EKF2_REQ_NSATS is 6
  return g;
}

}  // namespace homeward::hil
