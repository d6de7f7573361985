// The bench's vehicle as PX4's sensors must see it: the ICAO standard atmosphere's published
// pressures, a magnetometer whose heading is the vehicle's heading once the declination is
// added back (as PX4's EKF does from its own World Magnetic Model), specific force and rates
// in FRD, and a GPS fix at the position and velocity the bench flies.

#include <gtest/gtest.h>

#include <cmath>

#include "homeward/hil/px4_sensors.hpp"

namespace homeward::hil {
namespace {

TEST(Px4Sensors, TheBarometerReadsTheStandardAtmosphere) {
  // ICAO standard atmosphere (Doc 7488) tables: 1013.25 hPa at sea level, 954.61 at 500 m,
  // 898.76 at 1000 m, 794.95 at 2000 m; 15 C falling 6.5 C per km.
  EXPECT_NEAR(isa_pressure_hpa(0.0), 1013.25, 1e-9);
  EXPECT_NEAR(isa_pressure_hpa(500.0), 954.61, 0.05);
  EXPECT_NEAR(isa_pressure_hpa(1000.0), 898.76, 0.05);
  EXPECT_NEAR(isa_pressure_hpa(2000.0), 794.95, 0.05);
  EXPECT_NEAR(isa_temperature_c(1000.0), 8.5, 1e-9);
  VehicleTruth t;
  t.p_enu = Eigen::Vector3d(0, 0, 250.0);
  const Site site;  // 750 m above sea level
  const auto s = hil_sensor_of(t, Eigen::Vector3d(0, 0, 9.80665), site, MagneticField{}, 7);
  EXPECT_NEAR(s.abs_pressure, 898.76, 0.05);
  EXPECT_NEAR(s.pressure_alt, 1000.0, 1e-3);
  EXPECT_EQ(s.time_usec, 7u);
  EXPECT_EQ(s.fields_updated & 0x1FFF, 0x1BFFu) << "every field sent but the airspeed's";
}

TEST(Px4Sensors, TheMagnetometerGivesTheHeadingAndTheFieldsDip) {
  const MagneticField field;
  const Site site;
  for (double yaw_enu_deg : {0.0, 37.0, 90.0, 200.0, -120.0}) {
    VehicleTruth t;
    t.yaw = yaw_enu_deg * M_PI / 180.0;
    const auto s = hil_sensor_of(t, Eigen::Vector3d(0, 0, 9.80665), site, field, 0);
    const Eigen::Vector3d m(s.xmag, s.ymag, s.zmag);
    EXPECT_NEAR(m.norm(), field.strength_gauss, 1e-6);
    EXPECT_NEAR(std::atan2(m.z(), m.head<2>().norm()) * 180.0 / M_PI, field.inclination_deg, 1e-4);
    // A level compass: magnetic heading atan2(-y, x) (FRD), plus the declination, is the NED
    // heading, which is 90 degrees less the ENU yaw.
    const double heading_deg = std::atan2(-m.y(), m.x()) * 180.0 / M_PI + field.declination_deg;
    EXPECT_NEAR(std::remainder(heading_deg - (90.0 - yaw_enu_deg), 360.0), 0.0, 1e-4)
        << "ENU yaw " << yaw_enu_deg;
    EXPECT_NEAR(s.zacc, -9.80665, 1e-5) << "specific force at rest is up: -g on FRD z";
  }
}

TEST(Px4Sensors, RatesAreFrdAndTheGpsFixIsWhereTheVehicleFlies) {
  VehicleTruth t;
  t.rates_flu = Eigen::Vector3d(0.1, 0.2, 0.3);
  t.p_enu = Eigen::Vector3d(100.0, -50.0, 12.0);
  t.v_enu = Eigen::Vector3d(3.0, 4.0, -1.0);
  const Site site;
  const auto s = hil_sensor_of(t, Eigen::Vector3d(0, 0, 9.8), site, MagneticField{}, 0);
  EXPECT_FLOAT_EQ(s.xgyro, 0.1f);
  EXPECT_FLOAT_EQ(s.ygyro, -0.2f);
  EXPECT_FLOAT_EQ(s.zgyro, -0.3f);
  const auto g = hil_gps_of(t, site, true, 42);
  const Eigen::Vector2d back = lat_lon_to_enu(site, g.lat, g.lon);
  EXPECT_NEAR(back.x(), 100.0, 0.02);
  EXPECT_NEAR(back.y(), -50.0, 0.02);
  EXPECT_EQ(g.alt, 762000) << "mm above mean sea level";
  EXPECT_EQ(g.vn, 400);
  EXPECT_EQ(g.ve, 300);
  EXPECT_EQ(g.vd, 100);
  EXPECT_EQ(g.vel, 500);
  EXPECT_EQ(g.fix_type, 3);
  EXPECT_GE(g.satellites_visible, 6) << "EKF2_REQ_NSATS";
  const auto lost = hil_gps_of(t, site, false, 43);
  EXPECT_EQ(lost.fix_type, 0);
  EXPECT_EQ(lost.lat, 0);
  EXPECT_EQ(lost.time_usec, 43u);
}

}  // namespace
}  // namespace homeward::hil
