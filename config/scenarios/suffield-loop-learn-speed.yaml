# Experiment (a)'s loop flown home by vision at the speed it was learned at (7 m/s), stretch by
# stretch from the map's vertex times, instead of the paper's 3 m/s (#36): the same learn, the
# same wind, GPS failing at the route's end.
name: suffield-loop-learn-speed
seed: 7
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0], [150, 80], [0, 80], [0, 10]]
learn: {speed_mps: 7}
return: {speed_mps: learn, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [2, 0, 0], gust_mps: 3}
gps_failure: {at: route_end}
faults: []
pass: {cross_track_max_m: 1.0, cross_track_rms_m: 0.35, home_error_max_m: 1.0}
