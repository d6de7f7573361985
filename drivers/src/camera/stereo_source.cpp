#include "homeward/drivers/camera/stereo_source.hpp"

#include <stdexcept>

#include "homeward/drivers/camera/calibration_file.hpp"
#include "homeward/drivers/camera/euroc_source.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/drivers/camera/v4l2_source.hpp"

namespace homeward::drivers {

FrameRange parse_frame_range(const std::string& text) {
  FrameRange r;
  const auto bad = [&text]() {
    return std::invalid_argument("frame range '" + text + "': expected A:B or A:B:STRIDE");
  };
  const auto first_colon = text.find(':');
  if (first_colon == std::string::npos) {
    throw bad();
  }
  const auto second_colon = text.find(':', first_colon + 1);
  const std::string a = text.substr(0, first_colon);
  const std::string b = text.substr(first_colon + 1, second_colon == std::string::npos
                                                         ? std::string::npos
                                                         : second_colon - first_colon - 1);
  const std::string s = second_colon == std::string::npos ? "" : text.substr(second_colon + 1);
  auto number = [&bad](const std::string& t) {
    std::size_t used = 0;
    const unsigned long long v = std::stoull(t, &used);
    if (used != t.size()) {
      throw bad();
    }
    return static_cast<std::size_t>(v);
  };
  try {
    if (!a.empty()) r.first = number(a);
    if (!b.empty()) r.last = number(b);
    if (!s.empty()) r.stride = number(s);
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (r.stride == 0 || r.last < r.first) {
    throw bad();
  }
  return r;
}

std::unique_ptr<StereoSource> open_stereo_source(const std::string& spec,
                                                 const SourceOptions& options) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "kitti") {
    return std::make_unique<KittiSource>(rest, options);
  }
  if (kind == "euroc") {
    return std::make_unique<EurocSource>(rest, options);
  }
  if (kind == "v4l2") {
    // v4l2:/dev/video0[:WIDTHxHEIGHT] with the per-eye size (ZED VGA: 672x376 at 15 Hz).
    std::string device = rest;
    uint16_t w = 672;
    uint16_t h = 376;
    const auto size_colon = rest.rfind(':');
    if (size_colon != std::string::npos) {
      device = rest.substr(0, size_colon);
      const std::string size = rest.substr(size_colon + 1);
      const auto x = size.find('x');
      if (x == std::string::npos) {
        throw std::runtime_error("camera '" + spec + "': size must be WIDTHxHEIGHT");
      }
      w = static_cast<uint16_t>(std::stoi(size.substr(0, x)));
      h = static_cast<uint16_t>(std::stoi(size.substr(x + 1)));
    }
    // A raw stream is useless without its rig's calibration: never a made-up one.
    if (options.calibration_file.empty()) {
      throw std::runtime_error("camera " + device +
                               ": a live camera needs its calibration (--calibration "
                               "SN<serial>.conf from the ZED, or an OpenCV stereo YAML)");
    }
    return std::make_unique<V4l2Source>(
        device, w, h, 15.0, read_stereo_calibration(options.calibration_file, cv::Size(w, h)));
  }
  throw std::runtime_error("camera source '" + spec +
                           "': expected kitti:DIR, euroc:DIR or v4l2:/dev/videoN");
}

}  // namespace homeward::drivers
