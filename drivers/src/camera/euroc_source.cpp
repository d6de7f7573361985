#include "homeward/drivers/camera/euroc_source.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <yaml-cpp/yaml.h>

#include "homeward/drivers/camera/stereo_rig.hpp"
#include "image_store.hpp"
#include "yaml_text.hpp"

namespace homeward::drivers {
namespace fs = std::filesystem;

namespace {

struct Camera {
  std::vector<int64_t> t_ns;
  std::vector<std::string> files;
  PinholeCamera intrinsics;
  cv::Matx44d T_body_sensor;
  double rate_hz = 20.0;
};

std::string where(const YAML::Mark& mark) {
  return mark.line >= 0 ? " (line " + std::to_string(mark.line + 1) + ")" : "";
}

std::vector<double> numbers(const YAML::Node& root, const std::string& key, std::size_t count,
                            const std::string& path) {
  // reset(), not operator=: assigning a YAML::Node writes through to the node it refers to.
  YAML::Node node;
  node.reset(root);
  for (std::size_t a = 0, b = 0; a != std::string::npos; a = b == std::string::npos ? b : b + 1) {
    b = key.find('.', a);
    node.reset(node[key.substr(a, b == std::string::npos ? std::string::npos : b - a)]);
    if (!node) {
      throw std::runtime_error(path + ": no " + key);
    }
  }
  if (!node.IsSequence() || node.size() != count) {
    throw std::runtime_error(path + where(node.Mark()) + ": " + key + " must be a list of " +
                             std::to_string(count) + " numbers");
  }
  std::vector<double> v;
  for (const auto& e : node) {
    try {
      v.push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      throw std::runtime_error(path + where(e.Mark()) + ": " + key + " holds '" +
                               e.as<std::string>("") + "', not a number");
    }
    if (!std::isfinite(v.back())) {
      throw std::runtime_error(path + where(e.Mark()) + ": " + key + " holds a non-finite number");
    }
  }
  return v;
}

// A sensor larger than a StereoFrame holds is played with --resize; beyond this it is a typo.
constexpr double kMaxSensorSide = 8192;

// rate_hz: a number in (0, 1000] Hz; 20 (EuRoC's) when absent. "twenty" was read as 20.
double rate_hz(const YAML::Node& root, const std::string& path) {
  const YAML::Node node = root["rate_hz"];
  if (!node) {
    return 20.0;
  }
  double hz = 0.0;
  try {
    hz = node.as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(path + where(node.Mark()) + ": rate_hz '" + node.as<std::string>("") +
                             "' is not a number (Hz)");
  }
  if (!(std::isfinite(hz) && hz > 0.0 && hz <= 1000.0)) {
    throw std::runtime_error(path + where(node.Mark()) + ": rate_hz must be in (0, 1000] Hz");
  }
  return hz;
}

// Intrinsics a camera can have: a positive focal length, the principal point on the image,
// a resolution the pipeline can work on, and radial-tangential coefficients of a real lens
// (|k1|, |k2| <= 10, |p1|, |p2| <= 1: a distortion of 1e6 folds the image onto itself and the
// rectification maps would be garbage).
void check_calibration(const std::vector<double>& intrinsics, const std::vector<double>& distortion,
                       const std::vector<double>& resolution, const std::string& path) {
  const double w = resolution[0];
  const double h = resolution[1];
  if (w != std::floor(w) || h != std::floor(h) || w < kMinImageWidth || h < kMinImageHeight ||
      w > kMaxSensorSide || h > kMaxSensorSide) {
    throw std::runtime_error(
        path + ": resolution must be whole pixels from " + std::to_string(kMinImageWidth) + "x" +
        std::to_string(kMinImageHeight) + " to " + std::to_string(kMaxSensorSide) + " a side");
  }
  if (!(intrinsics[0] > 0.0 && intrinsics[1] > 0.0)) {
    throw std::runtime_error(path + ": intrinsics fu, fv must be positive");
  }
  if (intrinsics[2] < 0.0 || intrinsics[2] > w || intrinsics[3] < 0.0 || intrinsics[3] > h) {
    throw std::runtime_error(path + ": intrinsics cu, cv must lie on the image");
  }
  if (std::abs(distortion[0]) > 10.0 || std::abs(distortion[1]) > 10.0 ||
      std::abs(distortion[2]) > 1.0 || std::abs(distortion[3]) > 1.0) {
    throw std::runtime_error(path +
                             ": distortion_coefficients are not a real lens's (expected |k1|, "
                             "|k2| <= 10 and |p1|, |p2| <= 1)");
  }
}

// T_BS must be a rigid transform: a rotation (orthonormal, determinant +1) and a translation,
// with the last row 0 0 0 1. A non-rigid one would shear every landmark.
void check_rigid(const std::vector<double>& T, const std::string& path) {
  const cv::Matx33d C(T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]);
  const double orthonormality = cv::norm(C.t() * C - cv::Matx33d::eye(), cv::NORM_INF);
  const bool last_row = T[12] == 0.0 && T[13] == 0.0 && T[14] == 0.0 && T[15] == 1.0;
  if (orthonormality > 1e-4 || cv::determinant(C) < 0.0 || !last_row) {
    throw std::runtime_error(path +
                             ": T_BS is not a rigid transform (its rotation must be orthonormal "
                             "with determinant +1, its last row 0 0 0 1)");
  }
}

// sensor.yaml as ETH distributes it: plain YAML (no OpenCV directive), comments, T_BS as
// {cols, rows, data}. An OpenCV-written copy with "%YAML:1.0" is read too.
void read_sensor_yaml(const fs::path& file, Camera& cam) {
  const std::string path = file.string();
  const std::string text = yaml_text::for_yaml_cpp(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + where(e.mark) + ": not valid YAML: " + e.msg);
  }
  const auto intrinsics = numbers(root, "intrinsics", 4, path);
  const auto distortion = numbers(root, "distortion_coefficients", 4, path);
  const auto resolution = numbers(root, "resolution", 2, path);
  const auto T = numbers(root, "T_BS.data", 16, path);
  const std::string model = root["distortion_model"].as<std::string>("radial-tangential");
  if (model != "radial-tangential") {
    throw std::runtime_error(path + ": distortion_model '" + model +
                             "' is not supported (expected radial-tangential)");
  }
  cam.rate_hz = rate_hz(root, path);
  check_calibration(intrinsics, distortion, resolution, path);
  check_rigid(T, path);
  cam.intrinsics.K =
      cv::Matx33d(intrinsics[0], 0, intrinsics[2], 0, intrinsics[1], intrinsics[3], 0, 0, 1);
  cam.intrinsics.distortion = distortion;
  cam.intrinsics.size = cv::Size(static_cast<int>(resolution[0]), static_cast<int>(resolution[1]));
  for (int i = 0; i < 16; ++i) {
    cam.T_body_sensor.val[i] = T[static_cast<std::size_t>(i)];
  }
}

// data.csv: "#timestamp [ns],filename" and one "t_ns,name.png" per image, CRLF or LF.
void read_data_csv(const fs::path& dir, Camera& cam) {
  const std::string csv = (dir / "data.csv").string();
  std::ifstream in(csv, std::ios::binary);
  if (!in) {
    throw std::runtime_error(csv + ": cannot be read");
  }
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) {
      line.pop_back();
    }
    if (line.empty() || line[0] == '#') {
      continue;
    }
    const auto comma = line.find(',');
    std::size_t used = 0;
    long long t = 0;
    try {
      t = std::stoll(line.substr(0, comma), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (comma == std::string::npos || used != comma || comma + 1 >= line.size()) {
      throw std::runtime_error(csv + " line " + std::to_string(number) + ": '" + line +
                               "': expected timestamp_ns,filename");
    }
    if (!cam.t_ns.empty() && t <= cam.t_ns.back()) {
      throw std::runtime_error(csv + " line " + std::to_string(number) +
                               ": timestamps must increase");
    }
    std::string file = line.substr(comma + 1);
    while (!file.empty() && file.front() == ' ') {
      file.erase(file.begin());
    }
    cam.t_ns.push_back(t);
    cam.files.push_back((dir / "data" / file).string());
  }
}

Camera read_camera(const fs::path& dir) {
  Camera cam;
  read_sensor_yaml(dir / "sensor.yaml", cam);
  read_data_csv(dir, cam);
  return cam;
}

// The first image (in time) whose timestamp the other camera has not.
std::string first_unpaired(const Camera& L, const Camera& R) {
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < L.t_ns.size() && j < R.t_ns.size() && L.t_ns[i] == R.t_ns[j]) {
    ++i;
    ++j;
  }
  if (i < L.t_ns.size() && (j >= R.t_ns.size() || L.t_ns[i] < R.t_ns[j])) {
    return L.files[i];
  }
  return j < R.t_ns.size() ? R.files[j] : std::string("(none)");
}

}  // namespace

struct EurocSource::Impl {
  std::string dir;
  // Pairs by timestamp: cam0 and cam1 are triggered together, and a pair is two images of the
  // same instant, never two neighbours in a listing.
  struct Pair {
    int64_t t_ns;
    std::string left;
    std::string right;
  };
  std::vector<Pair> pairs;
  std::vector<std::size_t> order;
  std::size_t position = 0;
  std::size_t unpaired = 0;
  std::unique_ptr<StereoRectifier> rectifier;
  cv::Matx44d T_body_camera;
  SourceOptions options;
  uint64_t sequence = 0;
};

EurocSource::EurocSource(const std::string& dir, const SourceOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->dir = dir;
  impl_->options = options;
  const fs::path root = fs::path(dir) / "mav0";
  if (!fs::is_directory(root / "cam0") || !fs::is_directory(root / "cam1")) {
    throw std::runtime_error(dir + ": not a EuRoC MAV sequence (no mav0/cam0 and mav0/cam1)");
  }
  const Camera L = read_camera(root / "cam0");
  const Camera R = read_camera(root / "cam1");
  std::size_t j = 0;
  for (std::size_t i = 0; i < L.t_ns.size(); ++i) {
    while (j < R.t_ns.size() && R.t_ns[j] < L.t_ns[i]) {
      ++j;
    }
    if (j < R.t_ns.size() && R.t_ns[j] == L.t_ns[i]) {
      impl_->pairs.push_back({L.t_ns[i], L.files[i], R.files[j]});
    }
  }
  impl_->unpaired = L.t_ns.size() + R.t_ns.size() - 2 * impl_->pairs.size();
  if (impl_->pairs.empty()) {
    throw std::runtime_error(dir + ": no cam0 image has a cam1 image of the same timestamp");
  }
  if (impl_->unpaired > 0 && !options.skip_bad_frames) {
    // As KITTI's unpaired names are: said, not silently dropped (a camera that lost frames).
    throw std::runtime_error(dir + ": " + std::to_string(impl_->unpaired) +
                             " images without a partner of the same timestamp in the other "
                             "camera, the first " +
                             first_unpaired(L, R) +
                             "; --skip-bad-frames plays the pairs there are and counts the rest");
  }
  // T_right_left = T_BS(right)^-1 T_BS(left): maps points of the left camera into the right.
  const cv::Matx44d T_rl = R.T_body_sensor.inv() * L.T_body_sensor;
  StereoRig rig;
  rig.source = (root / "cam0" / "sensor.yaml").string() + " and cam1";
  rig.left = L.intrinsics;
  rig.right = R.intrinsics;
  rig.C_right_left = T_rl.get_minor<3, 3>(0, 0);
  rig.r_right_left_in_right = cv::Vec3d(T_rl(0, 3), T_rl(1, 3), T_rl(2, 3));
  impl_->rectifier = std::make_unique<StereoRectifier>(rig);
  // The rectified left camera in the body frame: T_BS of cam0 turned by the rectification
  // (p_rectified = C_rectified_left p_left).
  cv::Matx44d T_left_rectified = cv::Matx44d::eye();
  const cv::Matx33d C_left_rectified = impl_->rectifier->C_rectified_left().t();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      T_left_rectified(r, c) = C_left_rectified(r, c);
    }
  }
  impl_->T_body_camera = L.T_body_sensor * T_left_rectified;
  impl_->order = playing_order(options, impl_->pairs.size(), dir);
  rate_hz_ = L.rate_hz / static_cast<double>(options.frames.stride);
}

EurocSource::~EurocSource() = default;

StereoCamera EurocSource::camera() const { return impl_->rectifier->camera(); }

cv::Matx44d EurocSource::T_body_camera() const { return impl_->T_body_camera; }

std::size_t EurocSource::unpaired() const { return impl_->unpaired; }

long EurocSource::remaining() const {
  return static_cast<long>(impl_->order.size() - impl_->position);
}

std::string EurocSource::describe() const {
  std::string d = "EuRoC " + impl_->dir + " (" + std::to_string(impl_->pairs.size()) + " pairs";
  if (impl_->unpaired > 0) {
    d += ", " + std::to_string(impl_->unpaired) + " images without a partner skipped";
  }
  return d + ")";
}

bool EurocSource::next(const StereoImageBuffer& out, StereoCapture& capture) {
  auto& s = *impl_;
  cv::Mat left, right;
  for (; s.position < s.order.size(); ++s.position, ++skipped_) {
    const Impl::Pair& pair = s.pairs[s.order[s.position]];
    left = cv::imread(pair.left, cv::IMREAD_GRAYSCALE);
    right = cv::imread(pair.right, cv::IMREAD_GRAYSCALE);
    if (!s.options.skip_bad_frames || (!left.empty() && !right.empty())) {
      break;
    }
  }
  if (s.position >= s.order.size()) {
    return false;
  }
  const Impl::Pair& pair = s.pairs[s.order[s.position]];
  const cv::Size size = s.rectifier->size();
  if (left.empty() || right.empty() || left.size() != size || right.size() != size) {
    error_ = (left.empty() || left.size() != size ? pair.left : pair.right) +
             ": cannot be decoded, or not at the calibrated resolution (--skip-bad-frames skips "
             "undecodable frames)";
    return false;
  }
  cv::Mat rect_l, rect_r;
  s.rectifier->rectify(left, right, rect_l, rect_r);
  const int w = s.options.width > 0 ? s.options.width : rect_l.cols;
  const int h = s.options.height > 0 ? s.options.height : rect_l.rows;
  if (!detail::fits(out, w, h, pair.left, error_)) {
    return false;
  }
  capture.width = static_cast<uint16_t>(w);
  capture.height = static_cast<uint16_t>(h);
  detail::store_gray(rect_l, w, h, out.left);
  detail::store_gray(rect_r, w, h, out.right);
  capture.camera = camera().resized(w, h);
  capture.sequence = s.sequence++;
  capture.t_ns = pair.t_ns;
  capture.exposure_us = 0;
  ++s.position;
  return true;
}

}  // namespace homeward::drivers
