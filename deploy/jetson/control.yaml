# homeward-control on a Jetson-class companion (4 cores or more, PREEMPT_RT kernel booted with
# isolcpus=3 nohz_full=3 rcu_nocbs=3): the loop alone on core 3, the drivers' I/O threads on
# core 2, perception on 0-2 (deploy/homeward-perception.service). Copy to
# /etc/homeward/control.yaml; every key not here keeps config/control.yaml's default.
rt:
  rate_hz: 50
  priority: 80
  cpu: 3
  lock_memory: true
  allow_non_rt: false
autopilot:
  device: /dev/autopilot       # deploy/99-homeward-autopilot.rules names the flight controller's port
  baud: 921600                 # SERIALn_BAUD = 921 (ArduPilot), or the TELEM port's (PX4 MAV_n_CONFIG)
  profile: ardupilot
  io_priority: 70
  io_cpu: 2
gimbal:
  bus: socketcan:can0          # deploy/80-homeward-can0.network: 1 Mbit/s
  io_priority: 65
  io_cpu: 2
flight_log:
  dir: /var/log/homeward
authority:
  # The autopilot's position-loss failsafe as it is set on the vehicle (README, "Deploying":
  # FS_EKF_ACTION 2, ALT_HOLD): the one mode change, with MAV_STATE_CRITICAL, that is not the
  # pilot's. Keep it equal to the autopilot's parameter.
  fs_ekf_action: 2
  com_posctl_navl: 0
