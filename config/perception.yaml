# homeward-perception defaults (homeward-perception --config config/perception.yaml). Every key
# is optional and these are the code's defaults (a test holds the two equal); an unknown key is
# an error. Units are in the names: _m metres, _rad radians, _px pixels, _s seconds.
#
# map_dir is left out on purpose: its default depends on who runs the process
# ($XDG_STATE_HOME/homeward/map, else ~/.local/state/homeward/map, /var/lib/homeward/map as root).
vo:
  features:
    type: orb                # orb | sift
    max_features: 1200       # per image, spread over the grid
    grid_cols: 8
    grid_rows: 4
    fast_threshold: 12       # ORB's FAST threshold (lower finds more on weak texture)
    levels: 4                # image pyramid levels
    scale_factor: 1.3        # between pyramid levels
  stereo:                    # left-right matching on rectified rows
    method: block            # block (matching along the row) | descriptor (right features too)
    block_half_size: 4       # the window is (2h + 1)^2 pixels
    block_uniqueness: 0.9    # best cost at most this times any other disparity's
    block_max_mean_difference: 20  # grey levels per pixel, window means removed
    min_disparity_px: 0.5
    max_disparity_px: 150.0
    max_row_error_px: 1.5
    max_descriptor_distance: 60  # Hamming, ORB
    ratio: 0.85              # best / second best
    pixel_sigma_px: 0.7      # measurement noise of a keypoint
    max_depth_m: 80.0        # farther: left-image-only and motion points (40 suits KITTI, not the bench)
    subpixel: true           # parabola fit of the disparity
  mlesac:                    # frame-to-keyframe motion (Torr and Zisserman's MLESAC)
    min_iterations: 60
    max_iterations: 300
    confidence: 0.999
    outlier_extent: 60.0     # side of the whitened box outliers spread over
    em_iterations: 4         # for the inlier fraction
    min_sample_spread_m: 0.1 # a minimal set closer than this is degenerate
  refine:                    # Levenberg-Marquardt on the inliers, Cauchy loss
    solver: analytic         # analytic (hand-written, the default) or ceres (the reference)
    cauchy_scale: 2.0        # in sigmas
    max_iterations: 10
    function_tolerance: 1.0e-6 # stop when a step lowers the cost by less than this share
    inlier_threshold: 3.0    # whitened reprojection error that counts as an inlier
  motion:                    # far landmarks triangulated across keyframes
    min_parallax_rad: 0.01   # about 0.6 degrees between the rays
    max_reprojection_px: 1.5
    ratio: 0.8
    max_descriptor_distance: 50
    pixel_sigma_px: 0.7
    max_depth_m: 300.0
  triangulate_from_motion: true
  match_ratio: 0.8           # frame-to-keyframe matching, best / second best
  max_match_distance: 64     # Hamming
  match_radius_px: 40.0      # around the motion prior's prediction (0: every pair compared)
  min_inliers: 25            # fewer: the frame's VO failed
  keyframe_min_inliers: 120  # fewer: this frame becomes a keyframe
  keyframe_translation_m: 1.0
  keyframe_rotation_rad: 0.17
resident_keyframes: 12       # learn: the newest keyframes' landmarks kept in RAM
snapshot_window: 16          # upcoming route vertices in each snapshot, 1-16
localization_thread: true    # false: inline on the frame thread (the bench's lockstep mode)
checkpoint_period_s: 1.0     # the return's progress saved beside the map
flight_log:
  dir: ""                    # a ULog file per run (homeward-log plot FILE); empty: none
refine: true                 # windowed bundle adjustment during learn
refinement:
  solver: schur              # schur (hand-written, about 4x faster) or ceres (the reference)
  window: 8                  # keyframes (the paper's 5-10)
  max_iterations: 8
  cauchy_scale: 2.0          # in sigmas
  pixel_sigma_px: 0.7
  min_shared_landmarks: 12   # fewer between two keyframes: VO's edge is kept as a prior
  every_keyframes: 3         # refine after every 3rd keyframe (each step in 2-3 windows)
