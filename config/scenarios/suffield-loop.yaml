# Experiment (a) of the paper: closed-loop visual return at 3 m/s along a loop of about 450 m,
# 12 m above the village, after learning it at 7 m/s under GPS. GPS fails at the route's end.
name: suffield-loop
seed: 7
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [2, 0, 0], gust_mps: 3}
gps_failure: {at: route_end}
faults: []
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
