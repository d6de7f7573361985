# Experiment (a) over the field the paper flew (world: grassland): the 450 m loop learned at
# 7 m/s and flown back at 3 m/s by vision, the light unchanged.
name: grassland-loop
seed: 7
world: {kind: grassland}
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [2, 0, 0], gust_mps: 3}
gps_failure: {at: route_end}
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0, min_localization_rate: 0.9}
bench:
  camera: {blur_from_exposure: true}  # smeared over the exposure the auto-exposure chose
