// homeward-camera: publishes a stereo source's frames to iceoryx as StereoFrame, at the
// source's rate, written straight into the loaned shared-memory chunk.
//   homeward-camera --source kitti:DIR|euroc:DIR|v4l2:/dev/video0 [--calibration FILE] [--frames
//   A:B[:S]]
//                   [--resize 672x376] [--speed 1.0] [--loop]
// RouDi must be running. Dataset frames are stamped with CLOCK_MONOTONIC at the moment they are
// "captured" (start time plus their offset in the dataset), as a live camera's would be.

#include <time.h>

#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "homeward/camera/frame_from_source.hpp"
#include "homeward/common/cli_checks.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/common/logging.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/runtime.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using namespace homeward;
  CLI::App app{"homeward-camera: stereo frames to iceoryx"};
  std::string source_spec;
  std::string frames;
  std::string resize;
  double speed = 1.0;
  bool loop = false;
  bool reverse = false;
  app.add_option("--source", source_spec, "kitti:DIR, euroc:DIR or v4l2:/dev/videoN")->required();
  app.add_option("--frames", frames, "dataset frames A:B[:STRIDE]");
  std::string calibration;
  app.add_option("--calibration", calibration,
                 "live camera's calibration: the ZED's SN<serial>.conf or an OpenCV stereo YAML")
      ->check(CLI::ExistingFile);
  app.add_option("--resize", resize, "WIDTHxHEIGHT for every image");
  app.add_option("--speed", speed, "playback speed for datasets")
      ->check(homeward::finite_range(0.001, 1000.0));
  app.add_flag("--loop", loop, "start a dataset again at its end");
  app.add_flag("--reverse", reverse, "play a dataset's frames last first");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember(log_level_names()));
  CLI11_PARSE(app, argc, argv);
  init_logging("homeward-camera", log_level);

  try {
    drivers::SourceOptions options;
    if (!frames.empty()) {
      options.frames = drivers::parse_frame_range(frames);
    }
    if (!resize.empty()) {
      drivers::parse_image_size(resize, options.width, options.height);
    }
    options.reverse = reverse;
    options.calibration_file = calibration;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // The source is opened (and every argument checked) before RouDi is asked for anything: a
    // bad source is said as such, not as "RouDi is not running".
    auto source = drivers::open_stereo_source(source_spec, options);
    ipc::init_runtime("homeward-camera");
    ipc::Publisher<ipc::StereoFrame> publisher(ipc::topics::kStereoFrame);
    uint64_t published = 0;
    uint64_t sequence = 0;
    do {
      if (!source) {
        source = drivers::open_stereo_source(source_spec, options);  // --loop: from the start
      }
      spdlog::info("{} at {:.1f} Hz", source->describe(), source->rate_hz() * speed);
      const bool live = source->remaining() < 0;
      const int64_t start = monotonic_now_ns();
      int64_t first_t = -1;
      bool ok = true;
      while (!g_stop && ok) {
        bool end = false;
        const bool sent = publisher.publish([&](ipc::StereoFrame& f) {
          if (!camera::read_frame(*source, f)) {
            end = true;
            return false;
          }
          f.sequence = sequence++;
          if (!live) {
            // Pace by the dataset's own timestamps, then stamp the frame as captured now.
            if (first_t < 0) {
              first_t = f.t_ns;
            }
            const int64_t offset = reverse ? first_t - f.t_ns : f.t_ns - first_t;
            const int64_t due = start + static_cast<int64_t>(offset / speed);
            timespec ts{static_cast<time_t>(due / kNsPerSecond),
                        static_cast<long>(due % kNsPerSecond)};
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
            f.t_ns = monotonic_now_ns();
          }
          return true;
        });
        if (end) {
          if (!source->error().empty()) {
            spdlog::error("{}", source->error());
            return 1;
          }
          ok = false;
        } else if (sent) {
          ++published;
        }
      }
      source.reset();
    } while (loop && !g_stop);
    spdlog::info("published {} frames", published);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
