# The lighting sweep over the field (homeward-mission --sweep config/scenarios/lighting): the
# short L learned at 7 m/s with the sun at azimuth 135 degrees, flown back at 3 m/s by vision
# with the sun moved by 60 degrees (azimuth 195): inliers and localization against the change.
name: sun-60
seed: 11
world: {kind: grassland}
lighting:
  learn: {sun_azimuth_deg: 135, sun_elevation_deg: 50}
  return: {sun_azimuth_deg: 195, sun_elevation_deg: 50}
route:
  altitude_m: 12
  waypoints: [[0, 0], [80, 0], [80, 60], [70, 70]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [1.5, 0, 0], gust_mps: 2}
gps_failure: {at: route_end}
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
