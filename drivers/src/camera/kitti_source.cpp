#include "homeward/drivers/camera/kitti_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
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

// A projection matrix line, with or without its "P0:" label: 12 finite numbers, or why not.
std::string parse_projection(const std::string& line, double p[12]) {
  std::istringstream in(line);
  std::string word;
  std::size_t i = 0;
  while (in >> word) {
    if (i == 0 && word.back() == ':') {
      continue;  // the label
    }
    if (i == 12) {
      return "more than 12 numbers";
    }
    double v = 0.0;
    std::size_t used = 0;
    try {
      v = std::stod(word, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != word.size() || !std::isfinite(v)) {
      return "'" + word + "' is not a finite number";
    }
    p[i++] = v;
  }
  return i == 12 ? "" : "expected 12 numbers, found " + std::to_string(i);
}

// Left and right images paired by file name; a name on one side only is an error naming it,
// and so is a gap in numeric names (times.txt and poses.txt are indexed by position).
void pair_images(const std::string& dir, const fs::path& left_dir, const fs::path& right_dir,
                 KittiSequence& seq) {
  const auto left = images_in(left_dir);
  const auto right = images_in(right_dir);
  std::map<std::string, std::string> right_by_name;
  for (const auto& r : right) {
    right_by_name[fs::path(r).filename().string()] = r;
  }
  std::vector<std::string> unpaired;
  for (const auto& l : left) {
    const auto it = right_by_name.find(fs::path(l).filename().string());
    if (it == right_by_name.end()) {
      unpaired.push_back(l);
      continue;
    }
    seq.left.push_back(l);
    seq.right.push_back(it->second);
    right_by_name.erase(it);
  }
  for (const auto& [name, path] : right_by_name) {
    unpaired.push_back(path);
  }
  if (!unpaired.empty()) {
    std::string list;
    for (std::size_t i = 0; i < unpaired.size() && i < 5; ++i) {
      list += (i > 0 ? ", " : "") + unpaired[i];
    }
    throw std::runtime_error(dir + ": " + std::to_string(unpaired.size()) +
                             " images without a partner of the same name in the other folder: " +
                             list + (unpaired.size() > 5 ? ", ..." : ""));
  }
  if (seq.left.empty()) {
    throw std::runtime_error(dir + ": no images in " + left_dir.string());
  }
  std::vector<long> missing;
  long previous = -1;
  for (const auto& l : seq.left) {
    char* end = nullptr;
    const std::string stem = fs::path(l).stem().string();
    const long n = std::strtol(stem.c_str(), &end, 10);
    if (end == stem.c_str() || *end != '\0') {
      return;  // not numbered: nothing to check
    }
    for (long k = previous + 1; previous >= 0 && k < n && missing.size() < 10; ++k) {
      missing.push_back(k);
    }
    previous = n;
  }
  if (!missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < missing.size(); ++i) {
      list += (i > 0 ? ", " : "") + std::to_string(missing[i]);
    }
    throw std::runtime_error(dir + ": frames missing from the numbering (" + list +
                             "); times and poses are indexed by frame, so a gap would misplace "
                             "every frame after it");
  }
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
  pair_images(dir_text, left_dir, right_dir, seq);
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
  int number = 0;
  auto parse = [&](const std::string& line, double p[12], const char* name) {
    const std::string problem = parse_projection(line, p);
    if (!problem.empty()) {
      throw std::runtime_error(calib.string() + " line " + std::to_string(number) + " (" + name +
                               "): " + problem);
    }
    if (p[0] <= 0.0 || p[5] <= 0.0) {
      throw std::runtime_error(calib.string() + " line " + std::to_string(number) + " (" + name +
                               "): the focal lengths fx and fy must be positive");
    }
    return true;
  };
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.rfind("P0:", 0) == 0) {
      have0 = parse(line, p0, "P0");
    } else if (line.rfind("P1:", 0) == 0) {
      have1 = parse(line, p1, "P1");
    } else if (line.find_first_not_of(" \t") != std::string::npos &&
               line.find(':') == std::string::npos) {
      // Unlabelled: the first line is P0, the second P1.
      if (unlabelled == 0) {
        have0 = parse(line, p0, "P0");
      } else if (unlabelled == 1) {
        have1 = parse(line, p1, "P1");
      }
      ++unlabelled;
    }
  }
  if (!have0 || !have1) {
    throw std::runtime_error(calib.string() + ": no " + (have0 ? "P1" : "P0") +
                             " projection matrix (a 'P0:' and a 'P1:' line, or two unlabelled "
                             "lines of 12 numbers)");
  }
  seq.camera = StereoCamera{p0[0], p0[5], p0[2], p0[6], -p1[3] / p1[0], 0, 0};
  if (seq.camera.baseline_m <= 0.0) {
    throw std::runtime_error(calib.string() + ": P1 gives a non-positive baseline");
  }
  std::ifstream times(dir / "times.txt");
  if (times) {
    for (double t = 0; times >> t;) {
      seq.times_s.push_back(t);
    }
    for (std::size_t i = 0; i < seq.times_s.size(); ++i) {
      if (!std::isfinite(seq.times_s[i]) || (i > 0 && seq.times_s[i] <= seq.times_s[i - 1])) {
        throw std::runtime_error((dir / "times.txt").string() + " line " + std::to_string(i + 1) +
                                 ": times must be finite and increasing");
      }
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
  order_ = playing_order(options_, sequence_.left.size(), dir);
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

bool KittiSource::next(const StereoImageBuffer& out, StereoCapture& capture) {
  cv::Mat left, right;
  std::size_t index = 0;
  for (; position_ < order_.size(); ++position_, ++skipped_) {
    index = order_[position_];
    left = cv::imread(sequence_.left[index], cv::IMREAD_GRAYSCALE);
    right = cv::imread(sequence_.right[index], cv::IMREAD_GRAYSCALE);
    if (!options_.skip_bad_frames || (!left.empty() && !right.empty())) {
      break;
    }
  }
  if (position_ >= order_.size()) {
    return false;
  }
  if (left.empty() || right.empty() || left.size() != right.size()) {
    const std::string& bad = left.empty() ? sequence_.left[index] : sequence_.right[index];
    error_ = bad + (left.empty() || right.empty()
                        ? ": cannot be decoded (--skip-bad-frames skips such frames)"
                        : ": its pair differs in size");
    return false;
  }
  if (left.cols < static_cast<int>(kMinImageWidth) ||
      left.rows < static_cast<int>(kMinImageHeight)) {
    error_ = sequence_.left[index] + ": " + std::to_string(left.cols) + "x" +
             std::to_string(left.rows) + " is smaller than the " + std::to_string(kMinImageWidth) +
             "x" + std::to_string(kMinImageHeight) + " the pipeline works on";
    return false;
  }
  const int w = options_.width > 0 ? options_.width : left.cols;
  const int h = options_.height > 0 ? options_.height : left.rows;
  if (!detail::fits(out, w, h, sequence_.left[index], error_)) {
    return false;
  }
  capture.width = static_cast<uint16_t>(w);
  capture.height = static_cast<uint16_t>(h);
  detail::store_gray(left, w, h, out.left);
  detail::store_gray(right, w, h, out.right);
  StereoCamera native = sequence_.camera;
  native.width = left.cols;
  native.height = left.rows;
  capture.camera = native.resized(w, h);
  capture.sequence = sequence_number_++;
  capture.t_ns = seconds_to_ns(sequence_.times_s[index]);
  capture.exposure_us = 0;
  last_index_ = index;
  ++position_;
  return true;
}

}  // namespace homeward::drivers
