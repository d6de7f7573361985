#include "homeward/drivers/camera/stereo_source.hpp"

#include <algorithm>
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
    // Digits only: stoull would take "-1" as 2^64 - 1.
    if (t.find_first_not_of("0123456789") != std::string::npos) {
      throw bad();
    }
    return static_cast<std::size_t>(std::stoull(t));
  };
  try {
    if (!a.empty()) r.first = number(a);
    if (!b.empty()) r.last = number(b);
    if (!s.empty()) r.stride = number(s);
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (r.stride == 0) {
    throw std::invalid_argument("frame range '" + text + "': the stride must be at least 1");
  }
  if (r.last <= r.first) {
    throw std::invalid_argument("frame range '" + text +
                                "': A:B takes frames A to B - 1, so B must be greater than A");
  }
  return r;
}

std::vector<std::size_t> playing_order(const SourceOptions& options, std::size_t frames,
                                       const std::string& source) {
  const FrameRange& r = options.frames;
  const std::string range =
      std::to_string(r.first) + ":" + (r.last == SIZE_MAX ? std::string() : std::to_string(r.last));
  if (r.first >= frames || (r.last != SIZE_MAX && r.last > frames)) {
    throw std::invalid_argument(source + ": frames " + range +
                                " are outside the dataset, which has " + std::to_string(frames) +
                                " frames (0:" + std::to_string(frames) + ")");
  }
  std::vector<std::size_t> order;
  for (std::size_t i = r.first; i < std::min(r.last, frames); i += r.stride) {
    order.push_back(i);
  }
  if (options.reverse) {
    std::reverse(order.begin(), order.end());
  }
  return order;
}

void parse_image_size(const std::string& text, uint16_t& width, uint16_t& height) {
  const auto x = text.find('x');
  const std::string w = text.substr(0, x);
  const std::string h = x == std::string::npos ? "" : text.substr(x + 1);
  const auto digits = [](const std::string& t) {
    return !t.empty() && t.size() <= 5 && t.find_first_not_of("0123456789") == std::string::npos;
  };
  if (!digits(w) || !digits(h)) {
    throw std::invalid_argument("image size '" + text +
                                "': expected WIDTHxHEIGHT, such as 672x376");
  }
  const unsigned long wv = std::stoul(w);
  const unsigned long hv = std::stoul(h);
  if (wv < kMinImageWidth || hv < kMinImageHeight || wv > kMaxImageWidth || hv > kMaxImageHeight) {
    throw std::invalid_argument(
        "image size '" + text + "': must be from " + std::to_string(kMinImageWidth) + "x" +
        std::to_string(kMinImageHeight) + " to " + std::to_string(kMaxImageWidth) + "x" +
        std::to_string(kMaxImageHeight) + " (what a StereoFrame holds)");
  }
  width = static_cast<uint16_t>(wv);
  height = static_cast<uint16_t>(hv);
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
      try {
        parse_image_size(rest.substr(size_colon + 1), w, h);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error("camera '" + spec + "': " + e.what());
      }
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
