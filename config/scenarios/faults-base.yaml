# The fault matrix's mission (homeward-mission --faults all): a short straight alley, learned at
# 7 m/s, flown back by vision at 3 m/s; each fault of the matrix is added to it in turn.
name: faults-base
seed: 5
route:
  altitude_m: 12
  waypoints: [[0, 0], [36, 0]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [1, 0, 0], gust_mps: 1}
gps_failure: {at: route_end}
hover_s: 2
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
