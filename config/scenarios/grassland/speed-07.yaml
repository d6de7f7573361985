# Experiment (b) over the field: learn and return at 7 m/s, the return flown by the autopilot
# under GPS (the taught headings), homeward localizing against the map all the way.
name: grassland-speed-7
seed: 21
world: {kind: grassland}
route:
  altitude_m: 12
  waypoints: [[0, 0], [120, 0], [120, 70]]
learn: {speed_mps: 7}
return: {speed_mps: 7, altitude_offset_m: 0, control: gps}
wind: {mean_mps: [1, 1, 0], gust_mps: 2}
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0, min_localization_rate: 0.9}
bench:
  camera: {blur_from_exposure: true}  # smeared over the exposure the auto-exposure chose
