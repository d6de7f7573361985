# The fault matrix's mission on the PX4 profile (OFFBOARD, COM_OF_LOSS_T, COM_OBL_RC_ACT):
# faults-base.yaml's alley, learned at 7 m/s and flown back by vision at 3 m/s.
name: faults-base-px4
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
bench:
  autopilot: {profile: px4}
