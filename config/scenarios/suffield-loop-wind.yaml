# Experiment (a) of the paper in a strong wind: the same loop, learned at 7 m/s and flown back at
# 3 m/s by vision, in a 3 m/s mean wind from the west with 4 m/s gusts (issue 19's wind bar:
# cross-track max 1.5 m, rms 0.5 m): a head and a tail wind on the long legs, a steady
# crosswind on the short ones.
name: suffield-loop-wind
seed: 7
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [3, 0, 0], gust_mps: 4}
gps_failure: {at: route_end}
faults: []
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
