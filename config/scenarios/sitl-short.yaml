# The CI mission against ArduPilot's own firmware (ArduCopter 4.5.7 SITL, in lockstep with the
# bench through its JSON interface): the same L through the village as ci-short, learned in
# AUTO at 7 m/s, GPS failed by SIM_GPS_DISABLE at the route's end, flown back at 3 m/s by
# vision in GUIDED_NOGPS.
name: sitl-short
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
  autopilot: {profile: ardupilot, backend: sitl}
