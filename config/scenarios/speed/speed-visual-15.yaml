# Experiment (a)'s loop, learned at 7 m/s, flown home by vision with the return commanded at
# 15 m/s (the paper's speed experiment flew its returns under GPS): the curves, the tilt limit
# and localization hold it back where they must.
name: speed-visual-15
seed: 7
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]
learn: {speed_mps: 7}
return: {speed_mps: 15, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [2, 0, 0], gust_mps: 3}
gps_failure: {at: route_end}
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0, min_localization_rate: 0.9}
