#include "homeward/drivers/camera/calibration_file.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

#include "yaml_text.hpp"

namespace homeward::drivers {

namespace {

using Ini = std::map<std::string, std::map<std::string, std::string>>;

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) {
    return "";
  }
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

Ini read_ini(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  Ini ini;
  std::string section;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    line = trim(line);
    if (line.empty() || line[0] == '#' || line[0] == ';') {
      continue;
    }
    if (line.front() == '[') {
      if (line.back() != ']') {
        throw std::runtime_error(path + " line " + std::to_string(number) +
                                 ": expected a [SECTION] header");
      }
      section = trim(line.substr(1, line.size() - 2));
      ini[section];
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos || section.empty()) {
      throw std::runtime_error(path + " line " + std::to_string(number) +
                               ": expected key=value inside a [SECTION]");
    }
    ini[section][trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
  }
  return ini;
}

double ini_number(const Ini& ini, const std::string& path, const std::string& section,
                  const std::string& key, std::optional<double> fallback = std::nullopt) {
  const auto s = ini.find(section);
  if (s == ini.end()) {
    throw std::runtime_error(path + ": no [" + section + "] section");
  }
  const auto k = s->second.find(key);
  if (k == s->second.end()) {
    if (fallback) {
      return *fallback;
    }
    throw std::runtime_error(path + ": [" + section + "] has no " + key);
  }
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(k->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != k->second.size() || !std::isfinite(v)) {
    throw std::runtime_error(path + ": [" + section + "] " + key + " = '" + k->second +
                             "' is not a finite number");
  }
  return v;
}

std::string zed_resolution(const cv::Size& s, const std::string& path) {
  static const std::map<std::pair<int, int>, std::string> names = {
      {{672, 376}, "VGA"},  {{1280, 720}, "HD"},  {{1920, 1080}, "FHD"},
      {{2208, 1242}, "2K"}, {{960, 600}, "SVGA"}, {{1920, 1200}, "FHD1200"}};
  const auto it = names.find({s.width, s.height});
  if (it == names.end()) {
    throw std::runtime_error(path + ": the ZED has no calibration for " + std::to_string(s.width) +
                             "x" + std::to_string(s.height) +
                             " eyes (expected 672x376, 1280x720, 1920x1080, 2208x1242, 960x600 "
                             "or 1920x1200)");
  }
  return it->second;
}

PinholeCamera zed_camera(const Ini& ini, const std::string& path, const std::string& section,
                         cv::Size size) {
  PinholeCamera c;
  c.K = cv::Matx33d(ini_number(ini, path, section, "fx"), 0, ini_number(ini, path, section, "cx"),
                    0, ini_number(ini, path, section, "fy"), ini_number(ini, path, section, "cy"),
                    0, 0, 1);
  c.distortion = {ini_number(ini, path, section, "k1"), ini_number(ini, path, section, "k2"),
                  ini_number(ini, path, section, "p1", 0.0),
                  ini_number(ini, path, section, "p2", 0.0),
                  ini_number(ini, path, section, "k3", 0.0)};
  c.size = size;
  return c;
}

cv::Mat matrix(const cv::FileStorage& fs, const std::string& path,
               std::initializer_list<const char*> keys, int rows, int cols_min, int cols_max) {
  std::string tried;
  for (const char* key : keys) {
    cv::Mat m;
    if (!fs[key].empty()) {
      fs[key] >> m;
      m.convertTo(m, CV_64F);
      if (m.cols * m.rows > 0 && (m.rows == 1 || m.cols == 1) && rows == 1) {
        m = m.reshape(1, 1);
      }
      if (m.rows != rows || m.cols < cols_min || m.cols > cols_max || !cv::checkRange(m)) {
        throw std::runtime_error(path + ": " + key + " must be a finite " + std::to_string(rows) +
                                 "x" + std::to_string(cols_min) +
                                 (cols_max != cols_min ? ".." + std::to_string(cols_max) : "") +
                                 " matrix");
      }
      return m;
    }
    tried += tried.empty() ? key : std::string(" or ") + key;
  }
  throw std::runtime_error(path + ": no " + tried);
}

}  // namespace

StereoRig read_zed_calibration(const std::string& path, cv::Size eye_size) {
  const Ini ini = read_ini(path);
  const std::string res = zed_resolution(eye_size, path);
  StereoRig rig;
  rig.source = path;
  rig.left = zed_camera(ini, path, "LEFT_CAM_" + res, eye_size);
  rig.right = zed_camera(ini, path, "RIGHT_CAM_" + res, eye_size);
  // The right eye sits Baseline (mm) along the left eye's x, offset by TY and TZ; its rotation
  // is the rotation vector (RX, CV, RZ), CV being the optical convergence about y. This is how
  // Stereolabs' own OpenCV samples hand the file to cv::stereoRectify.
  const cv::Vec3d rotation(ini_number(ini, path, "STEREO", "RX_" + res, 0.0),
                           ini_number(ini, path, "STEREO", "CV_" + res, 0.0),
                           ini_number(ini, path, "STEREO", "RZ_" + res, 0.0));
  cv::Mat C;
  cv::Rodrigues(rotation, C);
  rig.C_right_left = cv::Matx33d(C);
  const double baseline_mm = ini_number(ini, path, "STEREO", "Baseline");
  if (!(baseline_mm > 0.0)) {
    throw std::runtime_error(path + ": [STEREO] Baseline must be positive (millimetres)");
  }
  rig.r_right_left_in_right = cv::Vec3d(-baseline_mm, ini_number(ini, path, "STEREO", "TY", 0.0),
                                        ini_number(ini, path, "STEREO", "TZ", 0.0)) *
                              1e-3;
  return rig;
}

StereoRig read_opencv_stereo_calibration(const std::string& path, cv::Size eye_size) {
  const std::string ext = std::filesystem::path(path).extension().string();
  const std::string text = yaml_text::for_opencv(path, ext == ".xml");
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not an OpenCV calibration file: " + e.err);
  }
  if (!fs.isOpened()) {
    throw std::runtime_error(path + ": not an OpenCV calibration file");
  }
  StereoRig rig;
  rig.source = path;
  rig.left.K = cv::Matx33d(matrix(fs, path, {"M1", "camera_matrix_left", "K1"}, 3, 3, 3));
  rig.right.K = cv::Matx33d(matrix(fs, path, {"M2", "camera_matrix_right", "K2"}, 3, 3, 3));
  const cv::Mat d1 = matrix(fs, path, {"D1", "distortion_coefficients_left"}, 1, 4, 8);
  const cv::Mat d2 = matrix(fs, path, {"D2", "distortion_coefficients_right"}, 1, 4, 8);
  rig.left.distortion.assign(d1.ptr<double>(), d1.ptr<double>() + d1.cols);
  rig.right.distortion.assign(d2.ptr<double>(), d2.ptr<double>() + d2.cols);
  rig.C_right_left = cv::Matx33d(matrix(fs, path, {"R", "rotation"}, 3, 3, 3));
  cv::Mat T = matrix(fs, path, {"T", "translation"}, 1, 3, 3);
  rig.r_right_left_in_right = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  // Calibration tools write T in the unit of the board's squares; metres are expected here.
  if (cv::norm(rig.r_right_left_in_right) > 2.0) {
    throw std::runtime_error(path + ": T is " +
                             std::to_string(cv::norm(rig.r_right_left_in_right)) +
                             " long: expected metres (a baseline under 2 m)");
  }
  cv::Size size;
  for (const auto& [w, h] :
       {std::pair{"image_width", "image_height"}, std::pair{"width", "height"}}) {
    if (!fs[w].empty() && !fs[h].empty()) {
      size = cv::Size(static_cast<int>(fs[w]), static_cast<int>(fs[h]));
    }
  }
  if (size.empty()) {
    if (eye_size.empty()) {
      throw std::runtime_error(path + ": no image_width and image_height");
    }
    size = eye_size;
  } else if (!eye_size.empty() && size != eye_size) {
    throw std::runtime_error(path + ": calibrated for " + std::to_string(size.width) + "x" +
                             std::to_string(size.height) + ", the camera gives " +
                             std::to_string(eye_size.width) + "x" +
                             std::to_string(eye_size.height));
  }
  rig.left.size = rig.right.size = size;
  return rig;
}

StereoRig read_stereo_calibration(const std::string& path, cv::Size eye_size) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".conf") {
    return read_zed_calibration(path, eye_size);
  }
  if (ext == ".yaml" || ext == ".yml" || ext == ".xml") {
    return read_opencv_stereo_calibration(path, eye_size);
  }
  throw std::runtime_error(path +
                           ": unknown calibration format (expected a ZED SN<serial>.conf or an "
                           "OpenCV .yaml/.yml/.xml)");
}

}  // namespace homeward::drivers
