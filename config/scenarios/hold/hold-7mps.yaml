# HOLD's braking from 7 m/s: a 150 m straight alley learned at 7 m/s and flown back by vision
# at 7 m/s; 12 s into the return the operator holds for 8 s, then resumes. The report's
# faults[0].hold_drift_m is the distance from where HOLD began to where the vehicle stopped.
name: hold-7mps
seed: 5
route:
  altitude_m: 12
  waypoints: [[0, 0], [150, 0]]
learn: {speed_mps: 7}
return: {speed_mps: 7, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [1, 0, 0], gust_mps: 1}
gps_failure: {at: route_end}
faults:
  - {type: operator_hold, after: return, at_s: 12, duration_s: 8, expect: hold_recover}
hover_s: 2
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
