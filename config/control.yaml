# homeward-control defaults. Every key is optional; an unknown key is an error.
rt:
  rate_hz: 50          # up to 1000
  priority: 80         # SCHED_FIFO
  cpu: -1              # pin the loop to a CPU; -1: any
  lock_memory: true
  prefault_stack_kib: 256
  allow_non_rt: false  # fly without SCHED_FIFO and locked memory: a desk or a bench only
mission:
  gps_loss_confirm_s: 0.5
  arrival_radius_m: 1.5
  status_rate_hz: 10
  min_return_altitude_m: 1.0  # a return from IDLE: armed, this high, with a map
follower:
  mode: curvature      # curvature | paper (Warren et al.'s law as printed: mode paper,
                       # tau_theta 1.6, integral_time_s 0)
  speed_source: learn  # learn: each stretch at the speed it was learned at, within
                       # [min_speed_mps, max_speed_mps]; fixed: speed_mps everywhere
  speed_mps: 3.0
  max_speed_mps: 12.0
  min_speed_mps: 1.0
  zeta_theta: 0.9
  tau_theta: 1.2
  zeta_z: 0.8
  tau_z: 2.0           # 1.0 oscillates on ArduPilot (SITL): its climb rate is slew-limited
  tau_psi: 1.5
  max_tilt_rad: 0.30
  max_climb_rate_mps: 1.5
  max_yaw_rate_rad_s: 0.6
  altitude_offset_m: 0.0
  arrival_decel_mps2: 1.0
  curvature_span_m: 0.75 # curvature: the tangent's half chord along the route ahead
  lead_s: 0.3          # curvature: the turn fed forward this far ahead (the attitude's lag)
  max_lateral_accel_mps2: 1.5
  corner_decel_mps2: 1.0
  integral_time_s: 8.0 # integral action on the position error; 0: off (the paper's law)
  max_integral_accel_mps2: 1.5
  integral_band_m: 0.5  # the error integrated is clipped to this (a corner's transient)
  speed_integral_time_s: 4.0  # integral action on the speed along the path; 0: off
gimbal_controller:
  roll_limit_rad: 0.6
  pitch_min_rad: -0.5
  pitch_max_rad: 1.57
  yaw_limit_rad: 3.0
  max_rate_rad_s: 1.5
safety:
  snapshot_hold_s: 0.5
  snapshot_manual_s: 2.0
  localization_hold_s: 0.6
  localization_manual_s: 2.0
  min_inliers: 15
  max_position_sigma_m: 1.5
  max_jump_m: 2.0
  autopilot_timeout_s: 1.5
  gimbal_timeout_s: 3.0     # the links' liveness: these three are the drivers' too
  gimbal_offline_action: hold
  gimbal_status_timeout_s: 0.5
  operator_timeout_s: 5.0
  ack_timeout_s: 4.5        # > the driver's mode-switch schedule (PX4: 1.1 + 1 + 0.04 + 4 x 0.5 s)
  attitude_timeout_s: 0.3   # ATTITUDE older: release to the pilot (no heading to fly on)
authority:
  # The autopilot's own position-loss failsafe, the one mode change homeward does not take for
  # the pilot's (corroborated by MAV_STATE_CRITICAL, within the window after the GPS loss).
  # The firmware's values, read at link-up, replace these; they stand in where one never comes.
  fs_ekf_action: 1          # ArduPilot FS_EKF_ACTION: 1 LAND, 2 ALT_HOLD, 3 LAND always
  com_posctl_navl: 0        # PX4 COM_POSCTL_NAVL: 0 Altitude, 1 Land
  failsafe_window_s: 15.0
firmware_check:             # the firmware's parameters, read at link-up, that refuse a flight
  guid_timeout_max_s: 3.0   # a longer GUID_TIMEOUT flies a dead companion's last target longer
autopilot:
  device: /dev/ttyUSB0
  baud: 921600
  profile: ardupilot   # ardupilot (GUIDED_NOGPS) | px4 (OFFBOARD)
  system_id: 1
  component_id: 191
  target_system: 1
  target_component: 1
  setpoint_rate_hz: 50
  io_priority: 70      # the I/O thread at SCHED_FIFO (0: default scheduler), below rt.priority
  io_cpu: -1
gimbal:
  bus: ucan:/tmp/homeward-can0.sock   # or socketcan:can0
  node_id: 10
  gimbal_node_id: 20          # the gimbal's DroneCAN node id (the bench's is 20)
  learn_gimbal_node_id: false # true: take the id from the first gimbal Status (0 above)
  command_rate_hz: 50
  io_priority: 65             # the I/O thread at SCHED_FIFO (0: default scheduler)
  io_cpu: -1
mount:
  p_mount_in_body: [0.15, 0.0, -0.10]
  p_sensor_in_mount: [0.0, 0.0, 0.0]
ground:
  bind: 0.0.0.0:14551   # the ground link (MAVLink 2, signed) listens here
  ground: ""            # where status goes; empty: the address the ground station last used
  key_file: ""          # 64 hex digits, chmod 600; empty: no ground link
  status_rate_hz: 2
  heartbeat_rate_hz: 1
flight_log:
  dir: ""               # a ULog file per run goes here (homeward-log plot FILE); empty: none
