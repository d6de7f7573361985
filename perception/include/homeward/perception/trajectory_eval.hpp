#pragma once
// Trajectory files and their errors against ground truth: TUM ("t tx ty tz qx qy qz qw") and
// KITTI poses (12 numbers per line, the 3x4 T_first_current row-major).

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "homeward/common/se3.hpp"

namespace homeward::perception {

struct StampedPose {
  double t_s = 0.0;
  Transform T_first_current;
};

/// Throws std::runtime_error naming the file and line on malformed input.
std::vector<StampedPose> read_tum(const std::string& path);
std::vector<Transform> read_kitti_poses(const std::string& path);
/// Writes one TUM line per pose; times and poses have the same length.
void write_tum(std::ostream& out, const std::vector<double>& times_s,
               const std::vector<Transform>& poses);

struct DriftStats {
  double path_length_m = 0.0;      // of the ground truth
  double end_error_m = 0.0;        // |p_est(end) - p_gt(end)|
  double end_drift_percent = 0.0;  // end_error / path_length
  double ate_rmse_m = 0.0;         // RMSE of positions per frame (no alignment: same origin)
};

/// Compares positions frame by frame; estimate and truth must have the same length.
DriftStats drift(const std::vector<Transform>& estimate, const std::vector<Transform>& truth);

/// The same figures after aligning the estimate's positions to the truth's by Horn's method
/// (the rotation and translation that minimise the squared position errors, no scale: a stereo
/// trajectory has the metric scale), as the EuRoC benchmark's ATE is computed. The end error
/// is the aligned last position's.
DriftStats aligned_drift(const std::vector<Transform>& estimate,
                         const std::vector<Transform>& truth);

/// EuRoC's state_groundtruth_estimate0/data.csv: "timestamp_ns, p_RS_R xyz, q_RS wxyz, ..." per
/// row, as (t_ns, T_world_body). Throws std::runtime_error naming the file and line.
std::vector<std::pair<int64_t, Transform>> read_euroc_ground_truth(const std::string& path);
/// The ground truth's row nearest t_ns, if one is within tolerance_ns (EuRoC's rows are 5 ms
/// apart, and an image's time is within 5 us of one).
std::optional<Transform> ground_truth_at(const std::vector<std::pair<int64_t, Transform>>& rows,
                                         int64_t t_ns, int64_t tolerance_ns);
/// A camera's ground truth at each of times_s from EuRoC's rows (T_world_body) and the camera's
/// mounting (T_body_camera), in the first time's camera coordinates (T_first_current). Throws
/// std::runtime_error naming the time where no row is within tolerance_ns.
std::vector<Transform> euroc_camera_truth(const std::vector<std::pair<int64_t, Transform>>& rows,
                                          const std::vector<double>& times_s,
                                          const Transform& T_body_camera, int64_t tolerance_ns);

}  // namespace homeward::perception
