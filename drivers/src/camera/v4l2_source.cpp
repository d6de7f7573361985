#include "homeward/drivers/camera/v4l2_source.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "homeward/common/clock.hpp"
#include "image_store.hpp"

namespace homeward::drivers {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r = 0;
  do {
    r = ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

}  // namespace

V4l2Source::V4l2Source(const std::string& device, uint16_t eye_width, uint16_t height,
                       double rate_hz, const StereoRig& rig)
    : device_(device),
      eye_width_(eye_width),
      height_(height),
      rate_hz_(rate_hz),
      rectifier_(rig),
      raw_left_(height, eye_width, CV_8UC1),
      raw_right_(height, eye_width, CV_8UC1) {
  if (rectifier_.size() != cv::Size(eye_width, height)) {
    throw std::runtime_error(device_ + ": " + rig.source + " is for " +
                             std::to_string(rectifier_.size().width) + "x" +
                             std::to_string(rectifier_.size().height) + " eyes, not " +
                             std::to_string(eye_width) + "x" + std::to_string(height));
  }
  auto fail = [this](const std::string& what) {
    const std::string message = device_ + ": " + what + " (" + std::strerror(errno) + ")";
    if (fd_ >= 0) {
      close(fd_);
      fd_ = -1;
    }
    throw std::runtime_error(message);
  };
  if (eye_width_ > kMaxImageWidth || height_ > kMaxImageHeight) {
    throw std::runtime_error(device_ + ": " + std::to_string(eye_width_) + "x" +
                             std::to_string(height_) + " is larger than a source may write (" +
                             std::to_string(kMaxImageWidth) + "x" +
                             std::to_string(kMaxImageHeight) + ")");
  }
  fd_ = open(device_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    fail("cannot open the video device");
  }
  v4l2_capability cap{};
  if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
    fail("not a V4L2 device");
  }
  if ((cap.capabilities & V4L2_CAP_VIDEO_CAPTURE) == 0 ||
      (cap.capabilities & V4L2_CAP_STREAMING) == 0) {
    errno = ENOTSUP;
    fail("does not capture video by streaming");
  }
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = 2u * eye_width_;  // side by side
  fmt.fmt.pix.height = height_;
  fmt.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) {
    fail("VIDIOC_S_FMT");
  }
  if (fmt.fmt.pix.width != 2u * eye_width_ || fmt.fmt.pix.height != height_ ||
      fmt.fmt.pix.pixelformat != V4L2_PIX_FMT_YUYV) {
    errno = EINVAL;
    fail("does not offer " + std::to_string(2 * eye_width_) + "x" + std::to_string(height_) +
         " YUYV");
  }
  bytes_per_line_ = fmt.fmt.pix.bytesperline;
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = 1;
  parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(rate_hz_);
  xioctl(fd_, VIDIOC_S_PARM, &parm);  // best effort: not every camera lets the rate be set
  v4l2_requestbuffers req{};
  req.count = 4;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2) {
    fail("VIDIOC_REQBUFS");
  }
  buffer_count_ = std::min(req.count, 4u);
  for (unsigned i = 0; i < buffer_count_; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &buf) < 0) {
      fail("VIDIOC_QUERYBUF");
    }
    buffers_[i].length = buf.length;
    buffers_[i].start =
        mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (buffers_[i].start == MAP_FAILED) {
      fail("mmap");
    }
    if (xioctl(fd_, VIDIOC_QBUF, &buf) < 0) {
      fail("VIDIOC_QBUF");
    }
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) {
    fail("VIDIOC_STREAMON");
  }
}

V4l2Source::~V4l2Source() {
  if (fd_ >= 0) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
    for (unsigned i = 0; i < buffer_count_; ++i) {
      if (buffers_[i].start != nullptr && buffers_[i].start != MAP_FAILED) {
        munmap(buffers_[i].start, buffers_[i].length);
      }
    }
    close(fd_);
  }
}

std::string V4l2Source::describe() const {
  return "V4L2 " + device_ + " (" + std::to_string(eye_width_) + "x" + std::to_string(height_) +
         " per eye, side by side)";
}

bool V4l2Source::next(const StereoImageBuffer& out, StereoCapture& capture) {
  if (!detail::fits(out, eye_width_, height_, device_, error_)) {
    return false;
  }
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, 1000) <= 0) {
    error_ = device_ + ": no frame within 1 s";
    return false;
  }
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_DQBUF, &buf) < 0) {
    error_ = device_ + ": VIDIOC_DQBUF: " + std::strerror(errno);
    return false;
  }
  // YUYV: Y0 U Y1 V per two pixels; the luma bytes are every other byte. The left eye is the
  // left half of each row.
  const auto* src = static_cast<const uint8_t*>(buffers_[buf.index].start);
  for (uint32_t y = 0; y < height_; ++y) {
    const uint8_t* row = src + static_cast<std::size_t>(y) * bytes_per_line_;
    uint8_t* l = raw_left_.ptr<uint8_t>(static_cast<int>(y));
    uint8_t* r = raw_right_.ptr<uint8_t>(static_cast<int>(y));
    for (uint32_t x = 0; x < eye_width_; ++x) {
      l[x] = row[2 * x];
      r[x] = row[2 * (x + eye_width_)];
    }
  }
  xioctl(fd_, VIDIOC_QBUF, &buf);  // the raw pair is copied out: the driver may refill it
  capture.width = eye_width_;
  capture.height = height_;
  cv::Mat out_left(height_, eye_width_, CV_8UC1, out.left);
  cv::Mat out_right(height_, eye_width_, CV_8UC1, out.right);
  rectifier_.rectify(raw_left_, raw_right_, out_left, out_right);
  capture.camera = rectifier_.camera();
  capture.sequence = sequence_++;
  capture.exposure_us = 0;
  // The driver's timestamp is CLOCK_MONOTONIC for UVC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC).
  capture.t_ns = (buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) != 0
                     ? static_cast<int64_t>(buf.timestamp.tv_sec) * kNsPerSecond +
                           static_cast<int64_t>(buf.timestamp.tv_usec) * kNsPerUs
                     : monotonic_now_ns();
  return true;
}

}  // namespace homeward::drivers
