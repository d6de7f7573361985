# Warren et al. (2019)'s path-following law as printed, for comparison with the default follower
# (homeward-mission --control-config config/followers/paper.yaml): the next vertex's direction
# at the route speed, lateral PD with tau_theta 1.6 s, no curvature look-ahead, no integral.
follower:
  mode: paper
  tau_theta: 1.6
  integral_time_s: 0.0
