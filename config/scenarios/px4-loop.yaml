# The CI mission flown against the PX4 profile: OFFBOARD with normalised thrust, so homeward
# closes the vertical-speed loop itself, on VFR_HUD's climb once GPS (and with it PX4's
# LOCAL_POSITION_NED) is gone. The same L through the village as ci-short, learned at 7 m/s and
# flown back at 3 m/s by vision.
name: px4-loop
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
bench:
  autopilot:
    profile: px4
    params: {COM_OF_LOSS_T: 1.0, COM_OBL_RC_ACT: 0, COM_POS_FS_DELAY: 1.0, COM_POSCTL_NAVL: 0}
