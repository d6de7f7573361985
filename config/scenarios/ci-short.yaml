# The CI mission: a short L through the village (about 150 m), learned at 7 m/s, flown back
# at 3 m/s by vision after GPS fails at the route's end.
name: ci-short
seed: 11
route:
  altitude_m: 12
  waypoints: [[0, 0], [80, 0], [80, 60], [70, 70]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [1.5, 0, 0], gust_mps: 2}
gps_failure: {at: route_end}
faults: []
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
