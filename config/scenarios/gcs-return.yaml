# A mission driven only from the ground station: the operator starts the mission, starts the
# learn phase at altitude and, at the end of the route, sends "return" over the signed ground
# link while GPS is still good; the vehicle flies home by vision.
name: gcs-return
seed: 5
route:
  altitude_m: 12
  waypoints: [[0, 0], [36, 0]]
learn: {speed_mps: 7}
return: {speed_mps: 3, altitude_offset_m: 0, control: visual}
wind: {mean_mps: [1, 0, 0], gust_mps: 1}
gps_failure: {at: none}
operator: {return_at: route_end}
hover_s: 2
pass: {cross_track_max_m: 3.6, cross_track_rms_m: 1.5, home_error_max_m: 2.0}
