#pragma once
// The bench's vehicle as PX4's sensors see it, for PX4's simulator link (HIL_SENSOR at each
// sensor step, HIL_GPS at 10 Hz while GPS works). Pure: the bench's truth (ENU/FLU) and the
// site in, the MAVLink messages out (NED/FRD), as PX4's simulator_mavlink reads them:
// - IMU: specific force (m/s^2, [0, 0, -9.81] at rest) and rates (rad/s), body FRD;
// - magnetometer: the site's Earth field (gauss) rotated into the body, the field PX4's own
//   World Magnetic Model lookup must recognise within EKF2_MAG_CHK_STR (0.2 gauss) and
//   EKF2_MAG_CHK_INC (20 degrees) for the pre-arm checks to pass;
// - barometer: the ISA pressure (hPa) at the vehicle's altitude above mean sea level, with
//   SENS_BARO_QNH's 1013.25 hPa at sea level, its altitude and the ISA temperature;
// - GPS: lat/lon (degE7) and MSL altitude (mm) of the ENU position from the site's origin,
//   NED velocity (cm/s), fix 3 with EKF2_REQ_NSATS's satellites to spare, or fix 0 when GPS
//   fails (PX4's gps_loss then comes from the fix, as from a receiver that lost its sky).

#include <cstdint>

#include <Eigen/Core>

#include "homeward/drivers/mavlink/simulator_messages.hpp"
#include "homeward/hil/mission_plan.hpp"
#include "homeward/hil/vehicle_model.hpp"

namespace homeward::hil {

/// The Earth's magnetic field at the site (World Magnetic Model 2025 at CFB Suffield, 50.27 N
/// 111.18 W: declination 12.7 degrees east, inclination 72.9 degrees down, 0.561 gauss).
struct MagneticField {
  double declination_deg = 12.7;
  double inclination_deg = 72.9;
  double strength_gauss = 0.561;
  /// The field in NED (gauss).
  Eigen::Vector3d ned() const;
};

/// The ISA pressure (hPa) at `altitude_msl_m`, QNH 1013.25 hPa (ICAO Doc 7488 troposphere).
double isa_pressure_hpa(double altitude_msl_m);
/// The ISA temperature (degrees C) at `altitude_msl_m`.
double isa_temperature_c(double altitude_msl_m);

drivers::mavlink::HilSensor hil_sensor_of(const VehicleTruth& truth,
                                          const Eigen::Vector3d& specific_force_flu,
                                          const Site& site, const MagneticField& field,
                                          uint64_t time_usec);
drivers::mavlink::HilGps hil_gps_of(const VehicleTruth& truth, const Site& site, bool fix,
                                    uint64_t time_usec);

}  // namespace homeward::hil
