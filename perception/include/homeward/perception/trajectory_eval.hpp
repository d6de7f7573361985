#pragma once
// Trajectory files and their errors against ground truth: TUM ("t tx ty tz qx qy qz qw") and
// KITTI poses (12 numbers per line, the 3x4 T_first_current row-major).

#include <ostream>
#include <string>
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

}  // namespace homeward::perception
