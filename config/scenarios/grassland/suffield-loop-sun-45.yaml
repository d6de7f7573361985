# Experiment (a) over the field with the sun moved 45 degrees between teach and repeat (issue
# 19's bar: at least 98% of return keyframes localized, and the vehicle home): the shadows of
# the bushes and the fence posts turn and the faces' shading changes.
name: grassland-loop-sun-45
seed: 7
world: {kind: grassland}
lighting:
  learn: {sun_azimuth_deg: 135, sun_elevation_deg: 50}
  return: {sun_azimuth_deg: 180, sun_elevation_deg: 50}
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [2, 0, 0], gust_mps: 3}
gps_failure: {at: route_end}
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0, min_localization_rate: 0.98}
bench:
  camera: {blur_from_exposure: true}  # smeared over the exposure the auto-exposure chose
