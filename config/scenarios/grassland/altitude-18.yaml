# Experiment (c) over the field: learn at 12 m at 7 m/s, return at 18 m (6 m above the taught
# path) under GPS, homeward localizing against the map all the way (the paper: about 100
# inliers at this offset over grass).
name: grassland-altitude-18
seed: 21
world: {kind: grassland}
route:
  altitude_m: 12
  waypoints: [[0, 0], [120, 0], [120, 70]]
learn: {speed_mps: 7}
return: {speed_mps: 5, altitude_offset_m: 6, control: gps}
wind: {mean_mps: [1, 1, 0], gust_mps: 2}
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0, min_localization_rate: 0.9}
bench:
  camera: {blur_from_exposure: true}  # smeared over the exposure the auto-exposure chose
