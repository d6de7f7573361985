#pragma once
// Sources of rectified stereo pairs: datasets (KITTI odometry, EuRoC ASL) and live UVC stereo
// cameras through V4L2. Each writes straight into the caller's two image buffers (in practice
// a StereoFrame chunk loaned from iceoryx, which the camera process wraps), so a frame is
// copied once, from the decoder into shared memory, and says what it wrote: the size, the
// capture time and the pair's StereoCamera model. The sources know nothing of homeward's
// messages.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "homeward/common/stereo_camera.hpp"

namespace homeward::drivers {

/// The largest image a source writes (the camera process's StereoFrame holds as much).
inline constexpr uint32_t kMaxImageWidth = 1280;
inline constexpr uint32_t kMaxImageHeight = 720;
/// The smallest image a source writes: below it no feature survives ORB's 31-pixel border at
/// the pyramid's first levels, and OpenCV's extractor asserts rather than finding none.
inline constexpr uint32_t kMinImageWidth = 64;
inline constexpr uint32_t kMinImageHeight = 48;

/// Where a source writes one pair: two caller-owned 8-bit images of max_width * max_height
/// bytes each, rows packed at the pair's width.
struct StereoImageBuffer {
  uint8_t* left = nullptr;
  uint8_t* right = nullptr;
  uint32_t max_width = kMaxImageWidth;
  uint32_t max_height = kMaxImageHeight;
};

/// What a source says of the pair it wrote.
struct StereoCapture {
  uint16_t width = 0;
  uint16_t height = 0;
  uint64_t sequence = 0;
  int64_t t_ns = 0;          // the dataset's capture time, or CLOCK_MONOTONIC for live cameras
  uint16_t exposure_us = 0;  // 0 when unknown
  StereoCamera camera;       // the rectified pair's model at width x height
};

/// Which frames of a dataset to take: i with first <= i < last, every stride-th.
struct FrameRange {
  std::size_t first = 0;
  std::size_t last = SIZE_MAX;
  std::size_t stride = 1;
  bool contains(std::size_t i) const { return i >= first && i < last && (i - first) % stride == 0; }
};

/// Parses "A:B[:STRIDE]" (either bound may be empty; B > A, STRIDE >= 1). Throws
/// std::invalid_argument saying what was expected.
FrameRange parse_frame_range(const std::string& text);
/// Parses "WIDTHxHEIGHT", from kMinImageWidth x kMinImageHeight to kMaxImageWidth x
/// kMaxImageHeight. Throws
/// std::invalid_argument.
void parse_image_size(const std::string& text, uint16_t& width, uint16_t& height);

struct SourceOptions {
  FrameRange frames;
  /// Resize every image to this size (0 keeps the source's), scaling the calibration with it.
  uint16_t width = 0;
  uint16_t height = 0;
  /// Play the selected frames last first (a second pass flown the other way), keeping each
  /// frame's own timestamp. Datasets only.
  bool reverse = false;
  /// A live camera's calibration: the ZED's SN<serial>.conf or an OpenCV stereo YAML/XML.
  std::string calibration_file;
  /// Datasets: an image that cannot be decoded is skipped and counted (skipped_frames())
  /// instead of ending the run with an error naming it.
  bool skip_bad_frames = false;
};

/// The dataset indices a source plays, in playing order: options.frames of a dataset of
/// `frames` frames, last first when options.reverse. Throws std::invalid_argument, naming
/// source and its size, unless the range lies inside the dataset.
std::vector<std::size_t> playing_order(const SourceOptions& options, std::size_t frames,
                                       const std::string& source);

class StereoSource {
 public:
  virtual ~StereoSource() = default;
  /// Writes the next pair into out and says what it wrote in capture. False at the end or on
  /// an error (a pair larger than out holds is one).
  virtual bool next(const StereoImageBuffer& out, StereoCapture& capture) = 0;
  /// Nominal frame rate, for pacing playback.
  virtual double rate_hz() const = 0;
  /// Frames left to read (datasets), or -1 for a live camera.
  virtual long remaining() const = 0;
  virtual std::string describe() const = 0;
  /// Why next() returned false, when it was an error rather than the end.
  virtual const std::string& error() const = 0;
  /// Frames skipped as undecodable (with SourceOptions::skip_bad_frames).
  virtual std::size_t skipped_frames() const { return 0; }
};

/// "kitti:DIR", "euroc:DIR" or "v4l2:/dev/videoN[:WIDTHxHEIGHT]" (v4l2 needs
/// options.calibration_file). Throws std::runtime_error naming the path and the problem.
std::unique_ptr<StereoSource> open_stereo_source(const std::string& spec,
                                                 const SourceOptions& options = {});

}  // namespace homeward::drivers
