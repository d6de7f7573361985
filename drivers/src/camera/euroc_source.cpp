#include "homeward/drivers/camera/euroc_source.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "image_store.hpp"

namespace homeward::drivers {
namespace fs = std::filesystem;

namespace {

struct Camera {
  std::vector<int64_t> t_ns;
  std::vector<std::string> files;
  cv::Matx33d K;
  cv::Vec4d distortion;
  cv::Size size;
  cv::Matx44d T_body_sensor;
  double rate_hz = 20.0;
};

std::vector<double> numbers(const cv::FileNode& node, const std::string& what,
                            const std::string& path) {
  std::vector<double> v;
  if (!node.isSeq()) {
    throw std::runtime_error(path + ": " + what + " is missing or not a list");
  }
  for (const auto& e : node) {
    v.push_back(static_cast<double>(e));
  }
  return v;
}

Camera read_camera(const fs::path& dir) {
  Camera cam;
  const std::string yaml = (dir / "sensor.yaml").string();
  // EuRoC's files start with OpenCV's "%YAML:1.0" directive, which cv::FileStorage reads.
  cv::FileStorage fs_in;
  try {
    fs_in.open(yaml, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(yaml + ": " + e.what());
  }
  if (!fs_in.isOpened()) {
    throw std::runtime_error(yaml + ": cannot be read");
  }
  const auto intrinsics = numbers(fs_in["intrinsics"], "intrinsics", yaml);
  const auto distortion =
      numbers(fs_in["distortion_coefficients"], "distortion_coefficients", yaml);
  const auto resolution = numbers(fs_in["resolution"], "resolution", yaml);
  const auto T = numbers(fs_in["T_BS"]["data"], "T_BS.data", yaml);
  if (intrinsics.size() != 4 || distortion.size() != 4 || resolution.size() != 2 ||
      T.size() != 16) {
    throw std::runtime_error(yaml +
                             ": expected 4 intrinsics, 4 distortion coefficients, a "
                             "2-element resolution and a 4x4 T_BS");
  }
  const std::string model = static_cast<std::string>(fs_in["distortion_model"]);
  if (!model.empty() && model != "radial-tangential") {
    throw std::runtime_error(yaml + ": distortion model '" + model + "' is not supported");
  }
  if (!fs_in["rate_hz"].empty()) {
    cam.rate_hz = static_cast<double>(fs_in["rate_hz"]);
  }
  cam.K = cv::Matx33d(intrinsics[0], 0, intrinsics[2], 0, intrinsics[1], intrinsics[3], 0, 0, 1);
  cam.distortion = cv::Vec4d(distortion[0], distortion[1], distortion[2], distortion[3]);
  cam.size = cv::Size(static_cast<int>(resolution[0]), static_cast<int>(resolution[1]));
  for (int i = 0; i < 16; ++i) {
    cam.T_body_sensor.val[i] = T[static_cast<std::size_t>(i)];
  }
  const std::string csv = (dir / "data.csv").string();
  std::ifstream in(csv);
  if (!in) {
    throw std::runtime_error(csv + ": cannot be read");
  }
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    const auto comma = line.find(',');
    if (comma == std::string::npos) {
      throw std::runtime_error(csv + ": malformed line '" + line + "'");
    }
    std::string file = line.substr(comma + 1);
    while (!file.empty() && (file.back() == '\r' || file.back() == ' ')) {
      file.pop_back();
    }
    cam.t_ns.push_back(std::stoll(line.substr(0, comma)));
    cam.files.push_back((dir / "data" / file).string());
  }
  return cam;
}

}  // namespace

struct EurocSource::Impl {
  std::string dir;
  Camera left;
  Camera right;
  cv::Mat map_lx, map_ly, map_rx, map_ry;
  ipc::StereoCalibration calibration;
  SourceOptions options;
  std::size_t index = 0;
  uint64_t sequence = 0;
};

EurocSource::EurocSource(const std::string& dir, const SourceOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->dir = dir;
  impl_->options = options;
  const fs::path root = fs::path(dir) / "mav0";
  impl_->left = read_camera(root / "cam0");
  impl_->right = read_camera(root / "cam1");
  auto& L = impl_->left;
  auto& R = impl_->right;
  if (L.size != R.size) {
    throw std::runtime_error(dir + ": cam0 and cam1 differ in resolution");
  }
  if (L.t_ns.size() != R.t_ns.size()) {
    throw std::runtime_error(dir + ": cam0 has " + std::to_string(L.t_ns.size()) +
                             " images, cam1 " + std::to_string(R.t_ns.size()));
  }
  // T_right_left = T_BS(right)^-1 T_BS(left): maps points of the left camera into the right.
  const cv::Matx44d T_rl = R.T_body_sensor.inv() * L.T_body_sensor;
  const cv::Matx33d R_rl(T_rl(0, 0), T_rl(0, 1), T_rl(0, 2), T_rl(1, 0), T_rl(1, 1), T_rl(1, 2),
                         T_rl(2, 0), T_rl(2, 1), T_rl(2, 2));
  const cv::Vec3d t_rl(T_rl(0, 3), T_rl(1, 3), T_rl(2, 3));
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(L.K, L.distortion, R.K, R.distortion, L.size, R_rl, t_rl, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0);
  cv::initUndistortRectifyMap(L.K, L.distortion, R1, P1, L.size, CV_16SC2, impl_->map_lx,
                              impl_->map_ly);
  cv::initUndistortRectifyMap(R.K, R.distortion, R2, P2, R.size, CV_16SC2, impl_->map_rx,
                              impl_->map_ry);
  impl_->calibration =
      ipc::StereoCalibration{P1.at<double>(0, 0), P1.at<double>(1, 1), P1.at<double>(0, 2),
                             P1.at<double>(1, 2), -P2.at<double>(0, 3) / P2.at<double>(0, 0)};
  rate_hz_ = L.rate_hz / static_cast<double>(options.frames.stride);
  impl_->index = options.frames.first;
}

EurocSource::~EurocSource() = default;

ipc::StereoCalibration EurocSource::calibration() const { return impl_->calibration; }

long EurocSource::remaining() const {
  const std::size_t end = std::min(impl_->options.frames.last, impl_->left.files.size());
  if (impl_->index >= end) {
    return 0;
  }
  const std::size_t stride = impl_->options.frames.stride;
  return static_cast<long>((end - impl_->index + stride - 1) / stride);
}

std::string EurocSource::describe() const {
  return "EuRoC " + impl_->dir + " (" + std::to_string(impl_->left.files.size()) + " frames)";
}

bool EurocSource::next(ipc::StereoFrame& frame) {
  auto& s = *impl_;
  const std::size_t end = std::min(s.options.frames.last, s.left.files.size());
  if (s.index >= end) {
    return false;
  }
  const cv::Mat left = cv::imread(s.left.files[s.index], cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(s.right.files[s.index], cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty() || left.size() != s.left.size || right.size() != s.right.size) {
    error_ = s.left.files[s.index] + ": cannot be decoded, or not at the calibrated resolution";
    return false;
  }
  cv::Mat rect_l, rect_r;
  cv::remap(left, rect_l, s.map_lx, s.map_ly, cv::INTER_LINEAR);
  cv::remap(right, rect_r, s.map_rx, s.map_ry, cv::INTER_LINEAR);
  const int w = s.options.width > 0 ? s.options.width : rect_l.cols;
  const int h = s.options.height > 0 ? s.options.height : rect_l.rows;
  frame.width = static_cast<uint16_t>(w);
  frame.height = static_cast<uint16_t>(h);
  detail::store_gray(rect_l, w, h, frame.left);
  detail::store_gray(rect_r, w, h, frame.right);
  frame.calibration = detail::scale_calibration(s.calibration, rect_l.cols, rect_l.rows, w, h);
  frame.sequence = s.sequence++;
  frame.t_ns = s.left.t_ns[s.index];
  s.index += s.options.frames.stride;
  return true;
}

}  // namespace homeward::drivers
