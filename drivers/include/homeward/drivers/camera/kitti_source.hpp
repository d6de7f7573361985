#pragma once
// The KITTI odometry layout, in both forms seen in practice:
// - official: image_0/ and image_1/ (left, right), calib.txt with "P0:" and "P1:" lines,
//   times.txt (seconds per frame);
// - the form of ../shared/data/kitti_odometry_seq1: image_l/ and image_r/, calib.txt whose first
//   two lines are P0 and P1 without labels, no times.txt (frames at 10 Hz from t = 0).
// fx = P0[0], cx = P0[2], fy = P0[5], cy = P0[6]; baseline = -P1[3] / P1[0].

#include <string>
#include <vector>

#include "homeward/drivers/camera/stereo_source.hpp"

namespace homeward::drivers {

struct KittiSequence {
  std::string dir;
  std::vector<std::string> left;  // image paths, in frame order
  std::vector<std::string> right;
  std::vector<double> times_s;
  StereoCamera camera;  // calib.txt's intrinsics and baseline; width, height 0: the images'
};

/// Reads the layout (file lists, calibration, times). Throws std::runtime_error.
KittiSequence read_kitti_sequence(const std::string& dir);

class KittiSource final : public StereoSource {
 public:
  KittiSource(const std::string& dir, const SourceOptions& options);
  bool next(const StereoImageBuffer& out, StereoCapture& capture) override;
  double rate_hz() const override { return rate_hz_; }
  long remaining() const override;
  std::string describe() const override;
  const std::string& error() const override { return error_; }
  std::size_t skipped_frames() const override { return skipped_; }
  const KittiSequence& sequence() const { return sequence_; }
  /// The dataset index of the frame the last next() returned.
  std::size_t last_index() const { return last_index_; }

 private:
  KittiSequence sequence_;
  SourceOptions options_;
  std::vector<std::size_t> order_;  // dataset indices to play, in playing order
  std::size_t position_ = 0;
  std::size_t last_index_ = 0;
  uint64_t sequence_number_ = 0;
  double rate_hz_ = 10.0;
  std::string error_;
  std::size_t skipped_ = 0;
};

}  // namespace homeward::drivers
