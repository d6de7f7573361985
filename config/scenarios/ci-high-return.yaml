# The return flown 6 m above the taught path (learned at 12 m, back at 18 m) by vision alone:
# the view from higher up still localizes against the map made lower down (the paper's
# experiment (c), short enough for CI). GPS fails at the end of the route.
name: ci-high-return
seed: 9
route:
  altitude_m: 12
  waypoints: [[0, 0], [40, 0], [40, 20]]
learn: {speed_mps: 6}
return: {speed_mps: 3, altitude_offset_m: 6, control: visual}
wind: {mean_mps: [1, 0, 0], gust_mps: 1}
gps_failure: {at: route_end}
hover_s: 3
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0, min_localization_rate: 0.9}
