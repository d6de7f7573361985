#include "homeward/drivers/camera/kitti_source.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "homeward/common/clock.hpp"
#include "image_store.hpp"

namespace homeward::drivers {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> images_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const auto ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".pgm")) {
      out.push_back(e.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A projection matrix line, with or without its "P0:" label. Returns false if unparsable.
bool parse_projection(const std::string& line, double p[12]) {
  std::istringstream in(line);
  std::string first;
  in >> first;
  std::size_t i = 0;
  if (first.empty()) {
    return false;
  }
  if (first.back() != ':') {
    try {
      p[i++] = std::stod(first);
    } catch (const std::exception&) {
      return false;
    }
  }
  while (i < 12 && in >> p[i]) {
    ++i;
  }
  return i == 12;
}

}  // namespace

KittiSequence read_kitti_sequence(const std::string& dir_text) {
  const fs::path dir(dir_text);
  KittiSequence seq;
  seq.dir = dir_text;
  fs::path left_dir = dir / "image_0";
  fs::path right_dir = dir / "image_1";
  if (!fs::is_directory(left_dir)) {
    left_dir = dir / "image_l";
    right_dir = dir / "image_r";
  }
  if (!fs::is_directory(left_dir) || !fs::is_directory(right_dir)) {
    throw std::runtime_error(dir_text +
                             ": not a KITTI odometry sequence (no image_0/image_1 "
                             "or image_l/image_r folders)");
  }
  seq.left = images_in(left_dir);
  seq.right = images_in(right_dir);
  if (seq.left.empty() || seq.left.size() != seq.right.size()) {
    throw std::runtime_error(dir_text + ": " + std::to_string(seq.left.size()) + " left and " +
                             std::to_string(seq.right.size()) + " right images");
  }
  const fs::path calib = dir / "calib.txt";
  std::ifstream in(calib);
  if (!in) {
    throw std::runtime_error(calib.string() + ": cannot be read");
  }
  double p0[12] = {};
  double p1[12] = {};
  bool have0 = false;
  bool have1 = false;
  int unlabelled = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("P0:", 0) == 0) {
      have0 = parse_projection(line, p0);
    } else if (line.rfind("P1:", 0) == 0) {
      have1 = parse_projection(line, p1);
    } else if (!line.empty() && line.find(':') == std::string::npos) {
      // Unlabelled: the first line is P0, the second P1.
      if (unlabelled == 0) {
        have0 = parse_projection(line, p0);
      } else if (unlabelled == 1) {
        have1 = parse_projection(line, p1);
      }
      ++unlabelled;
    }
  }
  if (!have0 || !have1 || p0[0] <= 0.0 || p1[0] <= 0.0) {
    throw std::runtime_error(calib.string() + ": no valid P0 and P1 projection matrices");
  }
  seq.calibration = ipc::StereoCalibration{p0[0], p0[5], p0[2], p0[6], -p1[3] / p1[0]};
  if (seq.calibration.baseline_m <= 0.0) {
    throw std::runtime_error(calib.string() + ": P1 gives a non-positive baseline");
  }
  std::ifstream times(dir / "times.txt");
  if (times) {
    for (double t = 0; times >> t;) {
      seq.times_s.push_back(t);
    }
    if (seq.times_s.size() != seq.left.size()) {
      throw std::runtime_error((dir / "times.txt").string() + ": " +
                               std::to_string(seq.times_s.size()) + " times for " +
                               std::to_string(seq.left.size()) + " frames");
    }
  } else {
    for (std::size_t i = 0; i < seq.left.size(); ++i) {
      seq.times_s.push_back(0.1 * static_cast<double>(i));  // KITTI's 10 Hz
    }
  }
  return seq;
}

KittiSource::KittiSource(const std::string& dir, const SourceOptions& options)
    : sequence_(read_kitti_sequence(dir)), options_(options) {
  for (std::size_t i = options_.frames.first;
       i < std::min(options_.frames.last, sequence_.left.size()); i += options_.frames.stride) {
    order_.push_back(i);
  }
  if (options_.reverse) {
    std::reverse(order_.begin(), order_.end());
  }
  if (sequence_.times_s.size() > 1) {
    const double span = sequence_.times_s.back() - sequence_.times_s.front();
    if (span > 0) {
      rate_hz_ = static_cast<double>(sequence_.times_s.size() - 1) / span /
                 static_cast<double>(options_.frames.stride);
    }
  }
}

long KittiSource::remaining() const { return static_cast<long>(order_.size() - position_); }

std::string KittiSource::describe() const {
  return "KITTI " + sequence_.dir + " (" + std::to_string(sequence_.left.size()) + " frames)";
}

bool KittiSource::next(ipc::StereoFrame& frame) {
  if (position_ >= order_.size()) {
    return false;
  }
  const std::size_t index = order_[position_];
  const cv::Mat left = cv::imread(sequence_.left[index], cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(sequence_.right[index], cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty() || left.size() != right.size()) {
    error_ = sequence_.left[index] + ": cannot be decoded, or its pair differs in size";
    return false;
  }
  const int w = options_.width > 0 ? options_.width : left.cols;
  const int h = options_.height > 0 ? options_.height : left.rows;
  if (w > static_cast<int>(ipc::StereoFrame::kMaxWidth) ||
      h > static_cast<int>(ipc::StereoFrame::kMaxHeight)) {
    error_ = sequence_.left[index] + ": larger than a StereoFrame holds";
    return false;
  }
  frame.width = static_cast<uint16_t>(w);
  frame.height = static_cast<uint16_t>(h);
  detail::store_gray(left, w, h, frame.left);
  detail::store_gray(right, w, h, frame.right);
  frame.calibration = detail::scale_calibration(sequence_.calibration, left.cols, left.rows, w, h);
  frame.sequence = sequence_number_++;
  frame.t_ns = seconds_to_ns(sequence_.times_s[index]);
  frame.exposure_us = 0;
  last_index_ = index;
  ++position_;
  return true;
}

}  // namespace homeward::drivers
