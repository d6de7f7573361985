// homeward-replay: perception offline over a recorded dataset.
//   homeward-replay learn --dataset kitti:DIR|euroc:DIR --trajectory OUT.tum [--map MAPDIR]
//                         [--frames A:B[:STRIDE]] [--resize WxH] [--config FILE]
//   homeward-replay evaluate --dataset kitti:DIR|euroc:DIR --trajectory T.tum --ground-truth F
// Runs homeward-perception's learn pipeline (PerceptionCore: VO, windowed refinement, the map
// store) over the frames, writes the per-frame trajectory of the left camera in the first
// frame's coordinates (TUM: t tx ty tz qx qy qz qw, t in seconds), and ends with a summary.

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "homeward/camera/frame_from_source.hpp"
#include "homeward/common/cli_checks.hpp"
#include "homeward/common/clock.hpp"
#include "homeward/common/output_paths.hpp"
#include "homeward/drivers/camera/euroc_source.hpp"
#include "homeward/drivers/camera/kitti_source.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"
#include "homeward/ipc/stereo_camera_msg.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/perception_core.hpp"
#include "homeward/perception/return_checkpoint.hpp"
#include "homeward/perception/return_tracker.hpp"
#include "homeward/perception/trajectory_eval.hpp"
#include "homeward/perception/visual_odometry.hpp"

// After Eigen (OpenCV's bridge needs it declared first).
#include <opencv2/core/eigen.hpp>

using namespace homeward;

namespace {

// SIGINT or SIGTERM during a learn: the frame loop stops at the next frame and the map as far
// as it got is finished (refinement applied, every record durable), put in place and reported.
// The handler then gives way to the default action, so that a second signal ends the process
// at once (the map's durable records survive that too).
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal_number) {
  g_stop_signal = signal_number;
  ::signal(signal_number, SIG_DFL);
}

void stop_learn_on_signals() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

drivers::SourceOptions source_options(const std::string& frames, const std::string& resize,
                                      const std::string& calibration) {
  drivers::SourceOptions options;
  if (!frames.empty()) {
    options.frames = drivers::parse_frame_range(frames);
  }
  if (!resize.empty()) {
    drivers::parse_image_size(resize, options.width, options.height);
  }
  options.calibration_file = calibration;
  return options;
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Frames at a camera's rate: frame k is handed over at k periods from the first; a frame whose
// work ends after the next one was handed over is one a camera that does not wait would have
// overwritten (a subscriber queue of one). Decoding the files is the replay's work, not
// perception's (a camera hands over pixels): its CPU time is measured apart, to be left out of
// the process's figure.
class FramePacer {
 public:
  explicit FramePacer(double hz)
      : period_ns_(hz > 0.0 ? static_cast<int64_t>(1e9 / hz) : 0), start_(monotonic_now_ns()) {}
  /// The next frame, decoded, at its time; false at the end of the source.
  bool next(drivers::StereoSource& source, ipc::StereoFrame& frame) {
    const double d0 = thread_cpu_ms();
    if (!camera::read_frame(source, frame)) {
      return false;
    }
    decode_cpu_ms_ += thread_cpu_ms() - d0;
    wait_for_frame();
    return true;
  }
  double decode_cpu_ms() const { return decode_cpu_ms_; }
  void wait_for_frame() {
    if (period_ns_ == 0) {
      return;
    }
    due_ = start_ + frames_ * period_ns_;
    const int64_t wait = due_ - monotonic_now_ns();
    if (wait > 0) {
      // nanosleep, not sleep_for (which sleeps on after EINTR): a stop signal cuts the wait.
      const timespec ts{static_cast<time_t>(wait / 1'000'000'000),
                        static_cast<long>(wait % 1'000'000'000)};
      ::nanosleep(&ts, nullptr);
    }
  }
  void frame_done() {
    if (period_ns_ == 0) {
      return;
    }
    late_ += monotonic_now_ns() > due_ + period_ns_ ? 1 : 0;
    ++frames_;
  }
  int late() const { return late_; }

 private:
  double decode_cpu_ms_ = 0.0;
  int64_t period_ns_;
  int64_t start_;
  int64_t due_ = 0;
  int64_t frames_ = 0;
  int late_ = 0;
};

// Per-stage times of the frame thread (decode excluded), median and p99, with the refinement
// thread's CPU per frame beside them: where a frame's time goes.
class StageProfile {
 public:
  void add(const perception::FrameReport& f) {
    const perception::VoTiming& t = f.vo.timing;
    const double values[] = {t.extraction_left_ms, t.extraction_right_ms,
                             t.stereo_ms,          t.matching_ms,
                             t.mlesac_ms,          t.refinement_ms,
                             t.keyframe_ms,        f.frame_ms - t.total_ms() - f.store_ms,
                             f.store_ms,           f.frame_ms};
    for (std::size_t k = 0; k < kStages; ++k) {
      ms_[k].push_back(values[k]);
    }
  }
  void print(double refinement_cpu_ms, int frames) const {
    std::printf("%-22s %8s %8s %8s\n", "stage (frame thread)", "median", "p99", "mean");
    for (std::size_t k = 0; k < kStages; ++k) {
      double sum = 0.0;
      for (double v : ms_[k]) {
        sum += v;
      }
      std::printf("%-22s %8.2f %8.2f %8.2f\n", kNames[k], percentile(ms_[k], 0.5),
                  percentile(ms_[k], 0.99), ms_[k].empty() ? 0.0 : sum / ms_[k].size());
    }
    std::printf("%-22s %26.2f\n", "refinement thread CPU", refinement_cpu_ms / std::max(1, frames));
  }

 private:
  static constexpr std::size_t kStages = 10;
  static constexpr const char* kNames[kStages] = {
      "extraction left", "extraction right", "stereo matching", "temporal matching",
      "MLESAC",          "pose refinement",  "keyframe",        "map bookkeeping",
      "store",           "whole frame"};
  std::array<std::vector<double>, kStages> ms_;
};

// The trajectory on the map as stored: keyframe poses from the graph's (refined) edges, each
// frame placed by its VO estimate against its keyframe.
std::vector<Transform> map_trajectory(
    const perception::PoseGraph& graph,
    const std::vector<std::pair<uint64_t, Transform>>& frame_in_keyframe,
    const std::vector<Transform>& fallback) {
  std::map<uint64_t, Transform> T_first_kf;
  std::vector<Transform> out;
  if (graph.vertices().empty()) {
    return fallback;
  }
  uint64_t id = graph.vertices().begin()->first;
  T_first_kf[id] = Transform();
  while (auto next = graph.next_privileged(id)) {
    T_first_kf[*next] = T_first_kf[id] * graph.transform(*next, id)->inverse();
    id = *next;
  }
  for (std::size_t i = 0; i < frame_in_keyframe.size(); ++i) {
    const auto& [kf, T_frame_kf] = frame_in_keyframe[i];
    const auto it = T_first_kf.find(kf);
    out.push_back(it != T_first_kf.end() ? it->second * T_frame_kf.inverse() : fallback[i]);
  }
  return out;
}

struct LearnOptions {
  std::string dataset, trajectory, frames, resize, config, ground_truth, map, calibration;
  std::string durable_log;
  bool refine = true;
  bool append = false;
  bool skip_bad_frames = false;
  bool force = false;        // replace an existing --trajectory
  double threaded_hz = 0.0;  // > 0: frames paced at this rate, as a camera delivers them
};

// One line per flush of the map store, "segment records bytes", written with write(2) the
// moment fdatasync returns: a crash test's witness of what was durable when the process died.
class DurableLog {
 public:
  explicit DurableLog(const std::string& path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      throw std::runtime_error(path + ": cannot be written: " + std::strerror(errno));
    }
  }
  ~DurableLog() { ::close(fd_); }
  DurableLog(const DurableLog&) = delete;
  DurableLog& operator=(const DurableLog&) = delete;
  void operator()(const perception::MapDurability& d) const {
    char line[96];
    const int n = std::snprintf(line, sizeof(line), "%u %llu %llu\n", d.segment,
                                static_cast<unsigned long long>(d.records),
                                static_cast<unsigned long long>(d.bytes));
    if (::write(fd_, line, static_cast<std::size_t>(n)) != n) {
      std::fprintf(stderr, "homeward-replay: the durable log could not be written\n");
    }
  }

 private:
  int fd_ = -1;
};

namespace fs = std::filesystem;

// An output written under a temporary name beside its final one and renamed into place only
// when the run succeeds (commit()); otherwise the temporary is removed. A run that fails leaves
// whatever was at the final name as it was.
class PartialOutput {
 public:
  explicit PartialOutput(std::string final_path)
      : final_(std::move(final_path)),
        temp_(final_ + ".partial-" + std::to_string(static_cast<long>(getpid()))) {}
  ~PartialOutput() {
    if (!committed_) {
      std::error_code ec;
      fs::remove_all(temp_, ec);
    }
  }
  PartialOutput(const PartialOutput&) = delete;
  PartialOutput& operator=(const PartialOutput&) = delete;
  const std::string& path() const { return temp_; }
  void commit() {
    std::error_code ec;
    fs::rename(temp_, final_, ec);
    if (ec) {
      throw std::runtime_error(final_ + ": cannot be put in place (from " + temp_ +
                               "): " + ec.message());
    }
    committed_ = true;
  }

 private:
  std::string final_;
  std::string temp_;
  bool committed_ = false;
};

bool non_empty_directory(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) && !fs::is_empty(path, ec);
}

// The benchmark's scratch: its maps go in a directory of their own inside `dir` (which must be
// new or empty, unless force), and only that is removed at the end, with `dir` if this run
// made it. Nothing that was there before is touched.
class BenchmarkDir {
 public:
  BenchmarkDir(const std::string& dir, bool force) : dir_(dir) {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
      throw std::runtime_error(dir + ": --map must name a directory, and this is a file");
    }
    if (non_empty_directory(dir) && !force) {
      throw std::runtime_error(dir +
                               ": the directory holds files; the benchmark needs a new or empty "
                               "one (--force uses it anyway, touching only its own files)");
    }
    created_ = fs::create_directories(dir, ec);
    if (ec) {
      throw std::runtime_error(dir + ": cannot be created: " + ec.message());
    }
    work_ = (fs::path(dir) / ("homeward-benchmark-" + std::to_string(getpid()))).string();
    if (!fs::create_directory(work_, ec)) {
      throw std::runtime_error(work_ + ": cannot be created" + (ec ? ": " + ec.message() : ""));
    }
  }
  ~BenchmarkDir() {
    std::error_code ec;
    fs::remove_all(work_, ec);
    if (created_) {
      fs::remove(dir_, ec);  // only if still empty
    }
  }
  BenchmarkDir(const BenchmarkDir&) = delete;
  BenchmarkDir& operator=(const BenchmarkDir&) = delete;
  const std::string& path() const { return work_; }

 private:
  std::string dir_;
  std::string work_;
  bool created_ = false;
};

// --map for learn: a new map (refused where a map or anything else already is, unless append,
// which goes on with the map there as a new session joined to its last vertex).
void check_learn_map(const std::string& map, bool append) {
  std::error_code ec;
  if (fs::exists(map, ec) && !fs::is_directory(map, ec)) {
    throw std::runtime_error(map + ": --map must name a directory, and this is a file");
  }
  if (append) {
    if (perception::segment_numbers(map).empty()) {
      throw std::runtime_error(map + ": --append needs a map there, and it holds none");
    }
    return;
  }
  if (non_empty_directory(map)) {
    const auto segments = perception::segment_numbers(map);
    throw std::runtime_error(
        map +
        (segments.empty() ? ": the directory is not empty"
                          : ": holds a map (" + std::to_string(segments.size()) + " segments)") +
        "; give --append to go on with it as a new session joined to its last vertex, or "
        "another directory");
  }
}

// --ground-truth for learn: KITTI's poses (as many as the frames taken need), or EuRoC's
// state_groundtruth_estimate0/data.csv with the rectified left camera's T_body_camera.
struct LearnTruth {
  std::vector<Transform> kitti;                      // by the dataset's frame index
  std::vector<std::pair<int64_t, Transform>> euroc;  // (t_ns, T_world_body)
  Transform T_body_camera;
  bool empty() const { return kitti.empty() && euroc.empty(); }
};

LearnTruth read_learn_ground_truth(const LearnOptions& o, const drivers::SourceOptions& options,
                                   const drivers::StereoSource& source) {
  LearnTruth truth;
  if (o.ground_truth.empty()) {
    return truth;
  }
  if (const auto* euroc = dynamic_cast<const drivers::EurocSource*>(&source)) {
    truth.euroc = perception::read_euroc_ground_truth(o.ground_truth);
    Eigen::Matrix4d T;
    cv::cv2eigen(euroc->T_body_camera(), T);
    truth.T_body_camera = Transform(T);
    return truth;
  }
  const auto* kitti = dynamic_cast<const drivers::KittiSource*>(&source);
  if (kitti == nullptr) {
    throw std::runtime_error("--ground-truth " + o.ground_truth +
                             ": ground truth goes with a kitti: or euroc: dataset, not " +
                             o.dataset);
  }
  truth.kitti = perception::read_kitti_poses(o.ground_truth);
  const std::size_t needed = std::min(options.frames.last, kitti->sequence().left.size());
  if (truth.kitti.size() < needed) {
    throw std::runtime_error(o.ground_truth + ": " + std::to_string(truth.kitti.size()) +
                             " poses, fewer than the frames taken need (" + std::to_string(needed) +
                             ")");
  }
  return truth;
}

// Where a learn run's map goes: without --map, a directory of this run's own, removed at the
// end; a new --map is written under a temporary name and put in place when the run succeeds
// (rename(2) puts it in place of an empty directory, if one is there); --append writes into
// the map there.
class LearnMapDir {
 public:
  explicit LearnMapDir(const LearnOptions& o) {
    if (o.map.empty()) {
      char name[] = "/tmp/homeward-replay-map-XXXXXX";
      if (mkdtemp(name) == nullptr) {
        throw std::runtime_error("cannot create a scratch map directory in /tmp");
      }
      scratch_ = name;
      path_ = scratch_ + "/map";
    } else if (!o.append) {
      new_map_.emplace(o.map);
      path_ = new_map_->path();
    } else {
      path_ = o.map;
    }
  }
  ~LearnMapDir() {
    if (!scratch_.empty()) {
      std::error_code ec;
      fs::remove_all(scratch_, ec);  // this run's own scratch directory
    }
  }
  LearnMapDir(const LearnMapDir&) = delete;
  LearnMapDir& operator=(const LearnMapDir&) = delete;

  const std::string& path() const { return path_; }
  void commit() {
    if (new_map_) {
      new_map_->commit();
    }
  }

 private:
  std::string scratch_;
  std::optional<PartialOutput> new_map_;
  std::string path_;
};

// What a learn run's frames left: VO's trajectory and each frame's place in its keyframe, the
// times, the counts.
struct LearnFrames {
  std::vector<std::size_t> frame_index;  // the dataset's index of each frame taken
  std::vector<Transform> estimate;       // VO's, in the first keyframe's coordinates
  std::vector<std::pair<uint64_t, Transform>> frame_in_keyframe;
  std::vector<double> frame_times, vo_ms, frame_ms;
  StageProfile profile;
  int n = 0, keyframes = 0, failures = 0;
  long total = 0;  // the frames the source had
  long motion_landmarks = 0, mono_inliers = 0;
  double cpu_per_frame_ms = 0.0, wall_per_frame_ms = 0.0, decode_per_frame_ms = 0.0;
  int late = 0;
};

LearnFrames learn_frames(perception::PerceptionCore& core, drivers::StereoSource& source,
                         const drivers::KittiSource* kitti, double threaded_hz) {
  LearnFrames f;
  auto frame = std::make_unique<ipc::StereoFrame>();
  ipc::LocalizationSnapshot snapshot;
  Transform T_first_keyframe;
  const long total = source.remaining();
  f.total = total;
  const double cpu0 = cpu_seconds();
  const int64_t wall0 = monotonic_now_ns();
  FramePacer pacer(threaded_hz);
  while (g_stop_signal == 0 && pacer.next(source, *frame)) {
    const int64_t t0 = monotonic_now_ns();
    const perception::FrameReport report = core.process(*frame, snapshot);
    f.frame_ms.push_back(static_cast<double>(monotonic_now_ns() - t0) / 1e6);
    pacer.frame_done();
    const perception::VoResult& r = report.vo;
    f.vo_ms.push_back(r.timing.total_ms());
    f.profile.add(report);
    const Transform T_first_frame = T_first_keyframe * r.T_frame_keyframe.inverse();
    if (r.new_keyframe) {
      T_first_keyframe = T_first_frame;
      ++f.keyframes;
    }
    f.failures += r.ok ? 0 : 1;
    f.motion_landmarks += r.motion_landmarks;
    f.mono_inliers += r.mono_inliers;
    f.frame_in_keyframe.emplace_back(snapshot.trunk_vertex_id,
                                     r.new_keyframe ? Transform() : r.T_frame_keyframe);
    f.frame_times.push_back(ns_to_seconds(frame->t_ns));
    if (kitti != nullptr) {
      f.frame_index.push_back(kitti->last_index());
    }
    f.estimate.push_back(T_first_frame);
    ++f.n;
    if (f.n % 50 == 0 || f.n == total) {
      std::fprintf(stderr, "\rhomeward-replay: frame %d/%ld, %d keyframes, %d inliers", f.n, total,
                   f.keyframes, r.inliers);
    }
  }
  if (!source.error().empty()) {
    throw std::runtime_error(source.error());
  }
  core.finish_refinement();
  const int n = std::max(1, f.n);
  f.cpu_per_frame_ms = (1e3 * (cpu_seconds() - cpu0) - pacer.decode_cpu_ms()) / n;
  f.wall_per_frame_ms = static_cast<double>(monotonic_now_ns() - wall0) / 1e6 / n;
  f.decode_per_frame_ms = pacer.decode_cpu_ms() / n;
  f.late = pacer.late();
  return f;
}

void print_learn_figures(const LearnOptions& o, const LearnFrames& f,
                         const perception::PerceptionCore& core) {
  const int n = f.n;
  std::printf(
      "frames %d, keyframes %d, VO failures %d; VO median %.1f ms, p99 %.1f ms; whole frame "
      "(VO, map, store) median %.1f ms, p99 %.1f ms; process CPU %.1f ms per frame, wall %.1f "
      "ms per frame\n",
      n, f.keyframes, f.failures, percentile(f.vo_ms, 0.5), percentile(f.vo_ms, 0.99),
      percentile(f.frame_ms, 0.5), percentile(f.frame_ms, 0.99), f.cpu_per_frame_ms,
      f.wall_per_frame_ms);
  std::printf("process CPU excludes decoding the image files (%.1f ms per frame)\n",
              f.decode_per_frame_ms);
  if (o.threaded_hz > 0.0) {
    std::printf(
        "paced at %.0f Hz: %d of %d frames not done within their %.1f ms period (dropped by a "
        "camera that does not wait); the process used %.0f%% of one core\n",
        o.threaded_hz, f.late, n, 1e3 / o.threaded_hz,
        100.0 * f.cpu_per_frame_ms * o.threaded_hz / 1e3);
  }
  f.profile.print(core.refinement_cpu_ms(), n);
  std::printf(
      "landmarks triangulated from motion: %.1f per keyframe; left-image-only inliers: "
      "%.1f per frame\n",
      f.keyframes > 0 ? static_cast<double>(f.motion_landmarks) / f.keyframes : 0.0,
      n > 0 ? static_cast<double>(f.mono_inliers) / n : 0.0);
  std::printf("pose refiner: %s\n", core.config().vo.refine.solver.c_str());
  if (o.refine) {
    const auto& ms = core.refinement_ms();
    std::printf(
        "windowed refinement by the %s solver: %zu runs, median %.1f ms, p99 %.1f ms, CPU %.1f ms "
        "per window\n",
        core.config().refinement.solver.c_str(), ms.size(), percentile(ms, 0.5),
        percentile(ms, 0.99),
        core.refinement_cpu_ms() / static_cast<double>(std::max<std::size_t>(1, ms.size())));
  }
  if (!o.map.empty() && core.storage_failures() == 0) {
    const perception::PoseGraph& graph = core.graph();
    std::printf("map %s: %zu vertices, %zu edges, %zu vertices' landmarks in RAM\n", o.map.c_str(),
                graph.vertex_count(), graph.edge_count(), graph.resident_landmark_vertices());
  }
}

// A map that could not be stored whole (a full disk, a read-only mount) is not a success: what
// is on disk is counted and said, nothing is put in place under the final names (the trajectory
// too is left as it was), and the run exits 1. An append has written into the map itself: what
// it holds is the earlier map and the vertices that reached the disk.
int refuse_incomplete_map(const LearnOptions& o, const std::string& stored_dir,
                          std::size_t vertices_made, uint64_t failures) {
  perception::PoseGraph stored;
  perception::MapStore::load(stored_dir, stored, false);
  const std::string where = o.map.empty() ? "the scratch map" : o.map;
  std::fprintf(stderr,
               "homeward-replay learn: the map could not be stored whole (%llu writes failed): "
               "%zu of the %zu vertices made are on disk; %s\n",
               static_cast<unsigned long long>(failures), stored.vertex_count(), vertices_made,
               o.append ? (where + " holds the earlier map and those").c_str()
                        : ("nothing was put in place as " + where +
                           ", and the trajectory was left as it was")
                              .c_str());
  return 1;
}

// SIGINT or SIGTERM mid-learn: the map as far as it got is kept (a learned route is flight
// time; its every record is durable once the core is closed), the trajectory is not written (it
// would evaluate part of the frames as if all), and the exit status is the shell's for the
// signal, 128 + its number.
int finish_interrupted(const LearnOptions& o, const LearnFrames& f,
                       std::unique_ptr<perception::PerceptionCore> core, LearnMapDir& map_dir) {
  const uint64_t failures = core->storage_failures();
  const std::size_t vertices_made = core->graph().vertex_count();
  core.reset();  // the refinement applied, every record durable, the segment closed
  const int signal_number = g_stop_signal;
  std::fprintf(stderr, "\nhomeward-replay learn: interrupted by %s after %d of %ld frames; ",
               signal_number == SIGINT ? "SIGINT" : "SIGTERM", f.n, f.total);
  if (failures > 0) {
    std::fprintf(stderr, "\n");
    refuse_incomplete_map(o, map_dir.path(), vertices_made, failures);
  } else if (o.map.empty()) {
    std::fprintf(stderr, "no --map, so nothing is kept\n");
  } else if (vertices_made == 0) {
    std::fprintf(stderr, "no vertex was made, so nothing was put in place as %s\n", o.map.c_str());
  } else {
    map_dir.commit();
    perception::PoseGraph stored;
    perception::MapStore::load(o.map, stored, false);
    std::fprintf(stderr,
                 "the map as far as it got is in place at %s (%zu vertices, durable); the "
                 "trajectory was not written (%s is as it was)\n",
                 o.map.c_str(), stored.vertex_count(), o.trajectory.c_str());
  }
  return 128 + signal_number;
}

// The ground truth of each frame taken, in the first one's camera coordinates (T_first_current
// of the rectified left camera). Throws where a EuRoC frame has no ground-truth row near it.
std::vector<Transform> truth_of_frames(const LearnOptions& o, const LearnFrames& f,
                                       const LearnTruth& truth) {
  if (!truth.euroc.empty()) {
    try {
      return perception::euroc_camera_truth(truth.euroc, f.frame_times, truth.T_body_camera,
                                            kNsPerMs / 2);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(o.ground_truth + ": " + e.what());
    }
  }
  std::vector<Transform> T_first_camera;
  for (const std::size_t i : f.frame_index) {
    T_first_camera.push_back(truth.kitti.at(i));
  }
  const Transform T_first_world = T_first_camera.front().inverse();
  for (auto& T : T_first_camera) {
    T = T_first_world * T;
  }
  return T_first_camera;
}

// Drift against the ground truth of the frames taken (skipped ones left out): VO's online
// estimate, and the refined map's where refining. KITTI's in the first frame's coordinates (the
// benchmark's drift); EuRoC's after Horn alignment (the benchmark's ATE, no scale).
void print_learn_drift(const LearnOptions& o, const LearnFrames& f, const LearnTruth& truth,
                       const std::vector<Transform>& refined_estimate) {
  if (truth.empty() || f.n == 0) {
    return;
  }
  const std::vector<Transform> gt = truth_of_frames(o, f, truth);
  const bool aligned = !truth.euroc.empty();
  auto figures = [&](const std::vector<Transform>& estimate) {
    return aligned ? perception::aligned_drift(estimate, gt) : perception::drift(estimate, gt);
  };
  const char* how = aligned ? ", Horn-aligned" : "";
  const auto d = figures(f.estimate);
  std::printf(
      "drift (VO, online%s): path %.2f m, end-point error %.3f m (%.2f%%), ATE RMSE %.4f m\n", how,
      d.path_length_m, d.end_error_m, d.end_drift_percent, d.ate_rmse_m);
  if (o.refine) {
    const auto dr = figures(refined_estimate);
    std::printf("drift (refined map%s): end-point error %.3f m (%.2f%%), ATE RMSE %.4f m\n", how,
                dr.end_error_m, dr.end_drift_percent, dr.ate_rmse_m);
  }
  if (aligned) {
    // The same without alignment, from the first frame (as KITTI's drift is counted).
    const auto dr = perception::drift(o.refine ? refined_estimate : f.estimate, gt);
    std::printf(
        "drift (%s, from the first frame): end-point error %.3f m (%.2f%%), ATE RMSE "
        "%.4f m\n",
        o.refine ? "refined map" : "VO", dr.end_error_m, dr.end_drift_percent, dr.ate_rmse_m);
  }
}

// The learn phase of homeward-perception's own PerceptionCore over a dataset: the same VO,
// windowed refinement, map store and memory manager as in flight.
int learn(const LearnOptions& given) {
  stop_learn_on_signals();  // before anything is made that a signal would leave behind
  check_output_file(given.trajectory, "--trajectory", given.force);
  LearnOptions o = given;
  drivers::SourceOptions options = source_options(o.frames, o.resize, o.calibration);
  perception::PerceptionConfig config;
  if (!o.config.empty()) {
    config = load_config<perception::PerceptionConfig>(o.config);
  }
  // The configuration's refine: false is honoured (it was overridden by the flag's default);
  // --no-refine turns it off either way.
  o.refine = o.refine && config.refine;
  config.refine = o.refine;
  config.localization_thread = true;  // the refinement in its own thread, as in flight
  // Every input is checked before anything is written: the dataset, the ground truth, the
  // map directory and the trajectory's folder.
  options.skip_bad_frames = o.skip_bad_frames;
  auto source = drivers::open_stereo_source(o.dataset, options);
  const auto* kitti = dynamic_cast<const drivers::KittiSource*>(source.get());
  const LearnTruth truth = read_learn_ground_truth(o, options, *source);
  // One writer per map: the lock is taken before the map is looked at, so that two runs on one
  // map cannot both find it as it was and number their vertices from the same last one.
  std::shared_ptr<perception::MapWriterLock> map_lock;
  if (!o.map.empty()) {
    map_lock = std::make_shared<perception::MapWriterLock>(o.map);
    check_learn_map(o.map, o.append);
  }
  LearnMapDir map_dir(o);
  config.map_dir = map_dir.path();
  PartialOutput trajectory_file(o.trajectory);
  std::ofstream trajectory(trajectory_file.path());
  if (!trajectory) {
    throw std::runtime_error(o.trajectory + ": cannot be written (" + trajectory_file.path() +
                             ": " + std::strerror(errno) + ")");
  }
  std::unique_ptr<DurableLog> durable_log;
  auto core = std::make_unique<perception::PerceptionCore>(config);
  if (map_lock) {
    core->hold_map_lock(map_lock);  // and kept here until the map is in place
  }
  if (!o.durable_log.empty()) {
    durable_log = std::make_unique<DurableLog>(o.durable_log);
    core->set_durable_listener([&log = *durable_log](const auto& d) { log(d); });
  }
  if (o.append) {
    core->resume_learn();
  } else {
    core->set_mode(ipc::PerceptionMode::kMap);
  }
  const LearnFrames f = learn_frames(*core, *source, kitti, o.threaded_hz);
  if (g_stop_signal != 0) {
    return finish_interrupted(o, f, std::move(core), map_dir);
  }
  const auto refined_estimate = map_trajectory(core->graph(), f.frame_in_keyframe, f.estimate);
  // The trajectory written is what the stored map says: refined when refining, else VO's.
  perception::write_tum(trajectory, f.frame_times, o.refine ? refined_estimate : f.estimate);
  trajectory.close();
  if (!trajectory) {
    throw std::runtime_error(o.trajectory + ": writing failed (" + trajectory_file.path() + ")");
  }
  std::fprintf(stderr, "\n");
  if (source->skipped_frames() > 0) {
    std::printf("%zu undecodable frames skipped\n", source->skipped_frames());
  }
  print_learn_figures(o, f, *core);
  print_learn_drift(o, f, truth, refined_estimate);
  const uint64_t failures = core->storage_failures();
  const std::size_t vertices_made = core->graph().vertex_count();
  core.reset();  // every record durable, the segment closed
  if (failures > 0) {
    return refuse_incomplete_map(o, map_dir.path(), vertices_made, failures);
  }
  trajectory_file.commit();
  map_dir.commit();
  return 0;
}

// Resident memory of this process, from /proc/self/statm (pages).
double rss_mib() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0;
  long resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

// A keyframe's worth of made-up landmarks, as many and as large on disk as real ones: random
// ORB-sized descriptors, points 5-25 m ahead, pixels around a VGA image's centre.
perception::StereoLandmarks synthetic_landmarks(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  perception::StereoLandmarks lm;
  lm.descriptors = cv::Mat(n, 32, CV_8U);
  cv::randu(lm.descriptors, 0, 255);
  for (int i = 0; i < n; ++i) {
    lm.points.emplace_back(u(rng), u(rng), 15.0 + u(rng));
    lm.covariances.push_back(Eigen::Matrix3d::Identity() * 0.01);
    lm.left_px.emplace_back(336.0 + u(rng), 188.0 + u(rng));
    lm.right_u.push_back(330.0 + u(rng));
    lm.octave.push_back(0);
  }
  return lm;
}

// A long synthetic route through the store and the memory manager: keyframes with as many
// landmarks as real ones, only a window resident. Prints resident memory as the route grows.
int memory(int keyframes, int landmarks_per_keyframe, const std::string& map_dir, int resident) {
  perception::MapStore store(map_dir);
  perception::PoseGraph graph;
  perception::MemoryManager manager(graph, map_dir);
  std::mt19937 rng(1);
  const double start_rss = rss_mib();
  std::printf("%10s %12s %14s %16s\n", "keyframes", "route (km)", "resident MiB",
              "map on disk MiB");
  for (int k = 0; k < keyframes; ++k) {
    auto lm = std::make_shared<perception::StereoLandmarks>(
        synthetic_landmarks(landmarks_per_keyframe, rng));
    perception::Vertex v;
    v.id = static_cast<uint64_t>(k);
    v.landmark_count = lm->size();
    v.location = store.append_vertex(v, *lm);
    v.landmarks = lm;
    graph.add_vertex(std::move(v));
    if (k > 0) {
      perception::Edge e;
      e.from = static_cast<uint64_t>(k - 1);
      e.to = static_cast<uint64_t>(k);
      e.T_to_from = Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -1.0));
      store.append_edge(e);
      graph.add_edge(e);
    }
    std::set<uint64_t> keep;
    for (int j = std::max(0, k - resident + 1); j <= k; ++j) {
      keep.insert(static_cast<uint64_t>(j));
    }
    manager.keep_only(keep);
    if ((k + 1) % std::max(1, keyframes / 10) == 0) {
      std::printf("%10d %12.2f %14.1f %16.1f\n", k + 1, (k + 1) / 1000.0, rss_mib(),
                  static_cast<double>(store.bytes_written()) / (1 << 20));
    }
  }
  std::printf(
      "memory: %d keyframes (1 m apart) of %d landmarks, %d resident: RSS %.1f MiB at the "
      "start, %.1f MiB at the end; %.1f KiB on disk per keyframe\n",
      keyframes, landmarks_per_keyframe, resident, start_rss, rss_mib(),
      static_cast<double>(store.bytes_written()) / 1024.0 / keyframes);

  // The return over the same route: the trunk walks back to the first vertex, one keyframe at
  // a time; the return's memory manager prefetches ahead in its own thread, and each step
  // migrates the localization window as the localizer does, counting the window's vertices
  // that were not resident when it needed them.
  {
    perception::ReturnMemory memory(graph, map_dir, true);
    perception::VoConfig vo_config;
    const perception::LocalizerConfig window;
    perception::MapLocalizer localizer(vo_config, window);
    const perception::ReturnTrackerConfig tracker_config;
    const double return_start_rss = rss_mib();
    double peak_rss = return_start_rss;
    int missing = 0;
    std::printf("%10s %12s %14s %10s\n", "returned", "left (km)", "resident MiB", "misses");
    for (int k = keyframes - 1; k >= 0; --k) {
      const auto trunk = static_cast<uint64_t>(k);
      memory.want(perception::prefetch_order(graph, trunk, true,
                                             window.window_before + tracker_config.prefetch_ahead,
                                             window.window_after + tracker_config.keep_behind));
      // About as long as a keyframe's localization takes on one core, so that the loader runs
      // at the pace it would in flight (one keyframe per metre at up to 15 m/s is far slower).
      const auto map = localizer.migrate(
          graph, trunk, window.window_before, window.window_after,
          [&](uint64_t id) { return memory.resident(id); }, &missing);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      peak_rss = std::max(peak_rss, rss_mib());
      const int done = keyframes - k;
      if (done % std::max(1, keyframes / 10) == 0) {
        std::printf("%10d %12.2f %14.1f %10d\n", done, k / 1000.0, rss_mib(), missing);
      }
      (void)map;
    }
    const auto stats = memory.stats();
    std::printf(
        "return memory: %d keyframes back to the start: RSS %.1f MiB at the start of the "
        "return, %.1f MiB peak, %.1f MiB at the end; %llu records loaded, %llu evicted, %zu "
        "resident; %d window vertices missing when the localizer needed them\n",
        keyframes, return_start_rss, peak_rss, rss_mib(),
        static_cast<unsigned long long>(stats.loads),
        static_cast<unsigned long long>(stats.evictions), stats.resident, missing);
  }
  return 0;
}

// CPU per return frame of PerceptionCore (the code homeward-perception flies) on a long route:
// the even frames of a KITTI sequence are learned; a long map is made of that route at both
// ends of `keyframes` synthetic vertices 1 m apart; the odd frames, reversed, are then flown
// back from a checkpoint at the far end (20 km from home on a 20 km route) and from one at the
// near end (the last metres home), and against the short learned map alone as the baseline.
// Localization runs inline, so each frame's CPU time is all of its work.
struct ReturnCpu {
  std::vector<double> cpu_ms;
  int localized = 0;
  double load_s = 0.0;
};

ReturnCpu fly_return(const std::string& dataset, const std::string& map_dir, uint64_t from) {
  perception::PerceptionConfig config;
  config.map_dir = map_dir;
  config.localization_thread = false;
  if (!perception::write_return_checkpoint(map_dir, from)) {
    throw std::runtime_error(map_dir + ": cannot write the return checkpoint");
  }
  drivers::SourceOptions options = source_options("1:51:2", "", "");
  options.reverse = true;
  auto source = drivers::open_stereo_source(dataset, options);
  perception::PerceptionCore core(config);
  ReturnCpu out;
  const int64_t t0 = monotonic_now_ns();
  core.set_mode(ipc::PerceptionMode::kLocalize);  // loads the map: once, before the first frame
  out.load_s = static_cast<double>(monotonic_now_ns() - t0) / 1e9;
  auto frame = std::make_unique<ipc::StereoFrame>();
  ipc::LocalizationSnapshot snapshot;
  while (camera::read_frame(*source, *frame)) {
    const double c0 = thread_cpu_ms();
    core.process(*frame, snapshot);
    out.cpu_ms.push_back(thread_cpu_ms() - c0);
    out.localized += snapshot.localized ? 1 : 0;
  }
  return out;
}

// The learned route twice, each copy followed by synthetic vertices 1 m apart (n after the
// near copy, the route's length; as many after the far copy as the localizer's window sees, so
// that both copies have the same surroundings); returns the far copy's last vertex.
uint64_t write_long_route(const perception::PoseGraph& learned, const std::string& dir, int n,
                          int landmarks_per_keyframe) {
  perception::MapStore store(dir);
  const uint64_t k = learned.vertex_count();
  auto copy = [&](uint64_t offset) {
    for (const auto& [id, v] : learned.vertices()) {
      perception::Vertex c = v;
      c.id = id + offset;
      store.append_vertex(c, *v.landmarks);
    }
    for (perception::Edge e : learned.edges()) {
      e.from += offset;
      e.to += offset;
      store.append_edge(e);
    }
  };
  std::mt19937 rng(1);
  // Vertices [first, first + count) with random landmarks, chained on from vertex first - 1.
  auto synthetic = [&](uint64_t first, uint64_t count) {
    for (uint64_t id = first; id < first + count; ++id) {
      perception::Vertex v;
      v.id = id;
      store.append_vertex(v, synthetic_landmarks(landmarks_per_keyframe, rng));
    }
  };
  auto join = [&](uint64_t from, uint64_t to) {
    for (uint64_t id = from; id < to; ++id) {
      perception::Edge e;
      e.from = id;
      e.to = id + 1;
      e.T_to_from = Transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -1.0));
      e.covariance = Matrix6d::Identity() * 1e-4;
      store.append_edge(e);
    }
  };
  const uint64_t far = k + static_cast<uint64_t>(n);  // the far copy's first vertex
  const uint64_t tail = 20;
  copy(0);
  synthetic(k, far - k);
  join(k - 1, far);
  copy(far);
  synthetic(far + k, tail);
  join(far + k - 1, far + k + tail - 1);
  return far + k - 1;
}

void print_return_cpu(const char* what, const ReturnCpu& r) {
  std::printf("%-44s %8.1f %8.1f %8.1f %6d/%zu %8.1f\n", what, percentile(r.cpu_ms, 0.5),
              percentile(r.cpu_ms, 0.9), percentile(r.cpu_ms, 1.0), r.localized, r.cpu_ms.size(),
              r.load_s);
}

int return_cpu(const std::string& dataset, int keyframes, int landmarks_per_keyframe,
               const std::string& work, int repeats) {
  LearnOptions lo;
  lo.dataset = dataset;
  lo.frames = "0:51:2";
  lo.trajectory = work + "/learn.tum";
  lo.map = work + "/learned";
  std::printf("learning the even frames of %s into %s\n", dataset.c_str(), lo.map.c_str());
  learn(lo);
  perception::PoseGraph learned;
  perception::MapStore::load(lo.map, learned, true);
  std::printf("writing a %d km route: the learned route at both ends of %d synthetic vertices\n",
              keyframes / 1000, keyframes);
  const uint64_t far_end =
      write_long_route(learned, work + "/long", keyframes, landmarks_per_keyframe);
  const uint64_t near_end = learned.vertex_count() - 1;
  // Interleaved and rotated, so that the machine's drift (other tenants, frequency, caches) falls
  // on all three alike.
  ReturnCpu base, start, end;
  auto pool = [](ReturnCpu& into, const ReturnCpu& more) {
    into.cpu_ms.insert(into.cpu_ms.end(), more.cpu_ms.begin(), more.cpu_ms.end());
    into.localized += more.localized;
    into.load_s = std::max(into.load_s, more.load_s);
  };
  for (int rep = 0; rep < repeats; ++rep) {
    for (int i = 0; i < 3; ++i) {  // each case first, second and third in turn
      switch ((rep + i) % 3) {
        case 0:
          pool(base, fly_return(dataset, lo.map, near_end));
          break;
        case 1:
          pool(start, fly_return(dataset, work + "/long", far_end));
          break;
        default:
          pool(end, fly_return(dataset, work + "/long", near_end));
      }
    }
  }
  std::printf(
      "\nCPU per return frame (ms, the frame thread; localization inline; %d interleaved "
      "runs of each)\n",
      repeats);
  std::printf("%-44s %8s %8s %8s %8s %8s\n", "", "median", "p90", "max", "localized", "load s");
  print_return_cpu("learned route alone (baseline)", base);
  char far_label[64];
  std::snprintf(far_label, sizeof(far_label), "start of the return, %.1f km from home",
                static_cast<double>(far_end) / 1000.0);
  print_return_cpu(far_label, start);
  print_return_cpu("end of the return, the last metres home", end);
  const double growth = percentile(end.cpu_ms, 0.5) / percentile(start.cpu_ms, 0.5) - 1.0;
  std::printf("end against start: %+.1f%% (median); start against the baseline: %+.1f%%\n",
              100.0 * growth,
              100.0 * (percentile(start.cpu_ms, 0.5) / percentile(base.cpu_ms, 0.5) - 1.0));
  return 0;
}

// The learned map for a return pass, every problem in it reported; throws where nothing of it
// can be flown.
void load_learned_map(const std::string& map_dir, perception::PoseGraph& graph) {
  if (!fs::is_directory(map_dir)) {
    throw std::runtime_error(
        map_dir + (fs::exists(map_dir) ? ": is not a directory" : ": no such map directory"));
  }
  if (perception::segment_numbers(map_dir).empty()) {
    throw std::runtime_error(map_dir + ": holds no map segments (graph-NNNN.log)");
  }
  const auto report = perception::MapStore::load(map_dir, graph, false);
  for (const auto& problem : report.problems) {
    std::fprintf(stderr, "homeward-replay: map: %s\n", problem.c_str());
  }
  if (graph.vertex_count() == 0) {
    throw std::runtime_error(map_dir + ": no usable vertices in the map's " +
                             std::to_string(report.segments) + " segments (" +
                             std::to_string(report.problems.size()) + " problems above)");
  }
}

// One row of the return's CSV: the chain's leaf in its trunk, and in the map's first vertex.
bool write_chain_row(std::ofstream& out, int64_t t_ns, const perception::LocalizationChain& chain,
                     const perception::PoseGraph& graph, uint64_t first_vertex, int inliers) {
  if (!chain.initialised()) {
    out << t_ns << ",0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0,0,1\n";
    return false;
  }
  const Transform T = chain.T_leaf_trunk();
  const Eigen::Quaterniond q = T.quaternion();
  const Transform T_first_leaf =
      graph.chain_transform(first_vertex, chain.trunk()).value_or(Transform()) * T.inverse();
  const Eigen::Quaterniond qm = T_first_leaf.quaternion();
  char line[512];
  std::snprintf(line, sizeof(line),
                "%lld,%d,%llu,%lld,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%d,%.6f,%.6f,%.6f,%.9f,"
                "%.9f,%.9f,%.9f\n",
                static_cast<long long>(t_ns), chain.localized() ? 1 : 0,
                static_cast<unsigned long long>(chain.trunk()),
                static_cast<long long>(graph.vertex(chain.trunk()).t_ns), T.r().x(), T.r().y(),
                T.r().z(), q.x(), q.y(), q.z(), q.w(), inliers, T_first_leaf.r().x(),
                T_first_leaf.r().y(), T_first_leaf.r().z(), qm.x(), qm.y(), qm.z(), qm.w());
  out << line;
  return chain.localized();
}

// What a return pass measured, as the operator reads it.
struct ReturnPassFigures {
  int frames = 0;
  int localized_frames = 0;
  double cpu_per_frame_ms = 0.0;
  double decode_per_frame_ms = 0.0;
  int late = 0;
  std::vector<double> localization_ms;
  std::vector<double> frames_late;
};

void print_return_pass(const ReturnPassFigures& f, const perception::PoseGraph& graph,
                       perception::ReturnTracker& tracker, int window, double threaded_hz) {
  const int n = f.frames;
  std::printf("frames %d, localized %d (%.1f%%), map of %zu vertices\n", n, f.localized_frames,
              n > 0 ? 100.0 * f.localized_frames / n : 0.0, graph.vertex_count());
  std::printf(
      "process CPU %.1f ms per frame, localization worker included, decoding the files "
      "excluded (%.1f ms per frame)\n",
      f.cpu_per_frame_ms, f.decode_per_frame_ms);
  if (threaded_hz > 0.0) {
    std::printf(
        "paced at %.0f Hz: %d of %d frames not done within their %.1f ms period; the "
        "process used %.0f%% of one core\n",
        threaded_hz, f.late, n, 1e3 / threaded_hz, 100.0 * f.cpu_per_frame_ms * threaded_hz / 1e3);
  }
  std::printf(
      "localization per keyframe, window of %d vertices: median %.1f ms, p99 %.1f ms "
      "(%zu keyframes)\n",
      2 * window + 1, percentile(f.localization_ms, 0.5), percentile(f.localization_ms, 0.99),
      f.localization_ms.size());
  if (threaded_hz > 0.0) {
    std::printf(
        "threaded at %.0f Hz: results %.0f frames late (median), %.0f at most; %llu keyframes "
        "skipped while the worker was busy\n",
        threaded_hz, percentile(f.frames_late, 0.5), percentile(f.frames_late, 1.0),
        static_cast<unsigned long long>(tracker.keyframes_skipped()));
  }
  const auto memory = tracker.memory_stats();
  std::printf(
      "return memory: %llu records loaded, %llu evicted, %zu resident at the end, %llu window "
      "vertices missing at localization\n",
      static_cast<unsigned long long>(memory.loads),
      static_cast<unsigned long long>(memory.evictions), memory.resident,
      static_cast<unsigned long long>(memory.misses));
}

// A second pass against a learned map: VO on the live frames, each live keyframe localized
// against the map around the chain's trunk, one CSV row per frame.
int return_pass(const std::string& dataset, const std::string& map_dir, const std::string& out_path,
                const std::string& frames, const std::string& resize, bool reverse, int window,
                double threaded_hz) {
  perception::PoseGraph graph;
  load_learned_map(map_dir, graph);
  drivers::SourceOptions options = source_options(frames, resize, "");
  options.reverse = reverse;
  auto source = drivers::open_stereo_source(dataset, options);
  perception::VoConfig vo_config;
  perception::VisualOdometry vo(vo_config);
  perception::ReturnTrackerConfig tracker_config;
  tracker_config.localizer.window_before = window;
  tracker_config.localizer.window_after = window;
  // Inline by default: every keyframe is localized on the frame it arrives with, so the
  // figures do not depend on how fast this machine replays the frames. Threaded: as in the
  // perception process, with the frames paced at the camera's rate so that results arrive as
  // many frames late as they would in flight.
  tracker_config.background = threaded_hz > 0.0;
  perception::ReturnTracker tracker(graph, map_dir, vo_config, tracker_config);
  ReturnPassFigures f;
  const perception::LocalizationChain& chain = tracker.chain();
  const uint64_t first_vertex = graph.vertices().begin()->first;
  PartialOutput out_file(out_path);  // in place only when the whole pass ran
  std::ofstream out(out_file.path());
  if (!out) {
    throw std::runtime_error(out_path + ": cannot be written (" + out_file.path() + ": " +
                             std::strerror(errno) + ")");
  }
  out << "t_ns,localized,trunk_id,trunk_t_ns,x,y,z,qx,qy,qz,qw,inliers,map_x,map_y,map_z,map_qx,"
         "map_qy,map_qz,map_qw\n";
  auto frame = std::make_unique<ipc::StereoFrame>();
  int n = 0;
  int64_t tick = 0;
  FramePacer pacer(threaded_hz);
  const double cpu0 = cpu_seconds();
  while (pacer.next(*source, *frame)) {
    tick += kNsPerSecond / 10;  // the chain sees time moving forward, whatever the order
    const auto r = vo.process(*frame);
    tracker.on_frame(r, vo, ipc::stereo_camera(*frame), tick);
    pacer.frame_done();
    if (tracker.applied().arrived && !tracker.applied().placement) {
      f.localization_ms.push_back(tracker.applied().ms);
      f.frames_late.push_back(tracker.applied().frames_late);
    }
    f.localized_frames +=
        write_chain_row(out, frame->t_ns, chain, graph, first_vertex, tracker.last_inliers()) ? 1
                                                                                              : 0;
    ++n;
  }
  if (!source->error().empty()) {
    throw std::runtime_error(source->error());
  }
  out.close();
  if (!out) {
    throw std::runtime_error(out_path + ": writing failed");
  }
  out_file.commit();
  tracker.wait_idle();
  const double cpu_per_frame_ms =
      (1e3 * (cpu_seconds() - cpu0) - pacer.decode_cpu_ms()) / std::max(1, n);
  f.frames = n;
  f.cpu_per_frame_ms = cpu_per_frame_ms;
  f.decode_per_frame_ms = pacer.decode_cpu_ms() / std::max(1, n);
  f.late = pacer.late();
  print_return_pass(f, graph, tracker, window, threaded_hz);
  return 0;
}

// A trajectory written by any build or tool (TUM, the left camera in the first frame's
// coordinates) against a dataset's ground truth, with the figures learn prints: the way to
// compare builds on the same data in one run.
int evaluate(const std::string& dataset, const std::string& trajectory_path,
             const std::string& ground_truth) {
  LearnOptions o;
  o.dataset = dataset;
  o.ground_truth = ground_truth;
  o.refine = false;
  drivers::SourceOptions options;
  const auto source = drivers::open_stereo_source(dataset, options);
  const LearnTruth truth = read_learn_ground_truth(o, options, *source);
  LearnFrames f;
  const auto* kitti = dynamic_cast<const drivers::KittiSource*>(source.get());
  for (const auto& p : perception::read_tum(trajectory_path)) {
    if (kitti != nullptr) {
      // KITTI's poses go by frame index: the frame whose time is this pose's.
      const auto& times = kitti->sequence().times_s;
      const auto at = std::min_element(times.begin(), times.end(), [&](double a, double b) {
        return std::abs(a - p.t_s) < std::abs(b - p.t_s);
      });
      if (at == times.end() || std::abs(*at - p.t_s) > 1e-3) {
        throw std::runtime_error(trajectory_path + ": no frame of " + dataset + " at " +
                                 std::to_string(p.t_s) + " s");
      }
      f.frame_index.push_back(static_cast<std::size_t>(at - times.begin()));
    }
    f.frame_times.push_back(p.t_s);
    f.estimate.push_back(p.T_first_current);
    ++f.n;
  }
  if (f.n == 0) {
    throw std::runtime_error(trajectory_path + ": no poses");
  }
  const std::vector<Transform> gt = truth_of_frames(o, f, truth);
  const auto aligned = perception::aligned_drift(f.estimate, gt);
  const auto from_first = perception::drift(f.estimate, gt);
  std::printf(
      "%s: %d poses, path %.2f m; Horn-aligned: ATE RMSE %.4f m, end-point error %.3f m "
      "(%.2f%%); from the first frame: ATE RMSE %.4f m, end-point error %.3f m (%.2f%%)\n",
      trajectory_path.c_str(), f.n, aligned.path_length_m, aligned.ate_rmse_m, aligned.end_error_m,
      aligned.end_drift_percent, from_first.ate_rmse_m, from_first.end_error_m,
      from_first.end_drift_percent);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-replay: perception over recorded datasets"};
  app.require_subcommand(1);
  auto* learn_cmd = app.add_subcommand("learn", "VO over a dataset, writing the trajectory");
  LearnOptions lo;
  learn_cmd->add_option("--dataset", lo.dataset, "kitti:DIR, euroc:DIR or v4l2:/dev/videoN")
      ->required();
  learn_cmd->add_option("--trajectory", lo.trajectory, "TUM trajectory to write")->required();
  learn_cmd->add_option("--map", lo.map, "map directory to write");
  learn_cmd->add_option("--frames", lo.frames, "frames A:B[:STRIDE]");
  learn_cmd->add_option("--resize", lo.resize, "WIDTHxHEIGHT");
  learn_cmd->add_option("--config", lo.config, "perception configuration (config/perception.yaml)");
  learn_cmd->add_option("--calibration", lo.calibration,
                        "a live camera's calibration (the ZED's SN<serial>.conf or OpenCV YAML)");
  bool no_refine = false;
  learn_cmd->add_flag("--no-refine", no_refine, "VO only, without the windowed refinement");
  learn_cmd->add_option("--ground-truth", lo.ground_truth,
                        "ground truth to report drift against: KITTI's poses.txt, or EuRoC's "
                        "mav0/state_groundtruth_estimate0/data.csv");
  learn_cmd->add_flag("--force", lo.force, "replace an existing --trajectory file");
  learn_cmd->add_flag("--append", lo.append,
                      "go on with the map already in --map, as a new session joined to its "
                      "last vertex (without it, a --map that holds anything is refused)");
  learn_cmd->add_flag("--skip-bad-frames", lo.skip_bad_frames,
                      "skip and count images that cannot be decoded instead of stopping");
  learn_cmd
      ->add_option("--threaded", lo.threaded_hz,
                   "frames paced at this rate (Hz), the refinement in its thread beside them; "
                   "counts the frames not done within their period")
      ->check(homeward::finite_range(1.0, 100.0));
  learn_cmd->add_option("--durable-log", lo.durable_log,
                        "append 'segment records bytes' each time the map store's fdatasync "
                        "returns (crash tests)");
  auto* memory_cmd = app.add_subcommand("memory", "resident memory over a long synthetic route");
  int mem_keyframes = 5000;
  int mem_landmarks = 400;
  int mem_resident = 12;
  std::string mem_map = "/tmp/homeward-memory-" + std::to_string(static_cast<long>(getpid()));
  memory_cmd->add_option("--keyframes", mem_keyframes, "keyframes, 1 m apart");
  memory_cmd->add_option("--landmarks", mem_landmarks, "landmarks per keyframe");
  memory_cmd->add_option("--resident", mem_resident, "keyframes kept in RAM");
  memory_cmd->add_option("--map", mem_map,
                         "scratch directory for the benchmark's maps (must be new or empty; "
                         "removed at the end)");
  bool mem_force = false;
  memory_cmd->add_flag("--force", mem_force,
                       "use a --map directory that holds files: the benchmark's own go at the "
                       "end, nothing else is touched");
  std::string mem_dataset;
  int mem_repeats = 3;
  memory_cmd->add_option("--repeats", mem_repeats, "with --dataset: interleaved runs of each case")
      ->check(CLI::Range(1, 20));
  memory_cmd->add_option("--dataset", mem_dataset,
                         "kitti:DIR: also CPU per return frame at the start and the end of the "
                         "route (PerceptionCore on the dataset's frames, at both ends of it)");
  auto* return_cmd = app.add_subcommand("return", "localize a second pass against a learned map");
  std::string r_dataset, r_map, r_out, r_frames;
  bool r_reverse = false;
  return_cmd->add_option("--dataset", r_dataset, "kitti:DIR or euroc:DIR")->required();
  return_cmd->add_option("--map", r_map, "map directory from homeward-replay learn")->required();
  return_cmd->add_option("--out", r_out, "per-frame CSV to write")->required();
  bool r_force = false;
  return_cmd->add_flag("--force", r_force, "replace an existing --out file");
  return_cmd->add_option("--frames", r_frames, "frames A:B[:STRIDE]");
  return_cmd->add_flag("--reverse", r_reverse, "play the frames last first");
  std::string r_resize;
  return_cmd->add_option("--resize", r_resize, "WIDTHxHEIGHT (as the map was learnt)");
  int r_window = 3;
  return_cmd->add_option("--window", r_window, "privileged vertices either side of the trunk")
      ->check(CLI::Range(0, 20));
  double r_threaded_hz = 0.0;
  return_cmd
      ->add_option("--threaded", r_threaded_hz,
                   "localize in the worker thread, frames paced at this rate (Hz)")
      ->check(homeward::finite_range(1.0, 100.0));
  auto* evaluate_cmd = app.add_subcommand(
      "evaluate", "a TUM trajectory (any build's) against the dataset's ground truth");
  std::string e_dataset, e_trajectory, e_truth;
  evaluate_cmd->add_option("--dataset", e_dataset, "kitti:DIR or euroc:DIR")->required();
  evaluate_cmd->add_option("--trajectory", e_trajectory, "TUM trajectory")->required();
  evaluate_cmd
      ->add_option("--ground-truth", e_truth,
                   "KITTI's poses.txt, or EuRoC's mav0/state_groundtruth_estimate0/data.csv")
      ->required();
  CLI11_PARSE(app, argc, argv);
  // Perception's frame pipeline is one thread by design (the refinement has its own): keep
  // OpenCV from spreading it over the cores, so that the timings are one core's.
  cv::setNumThreads(1);
  try {
    if (return_cmd->parsed()) {
      check_output_file(r_out, "--out", r_force);
      return return_pass(r_dataset, r_map, r_out, r_frames, r_resize, r_reverse, r_window,
                         r_threaded_hz);
    }
    if (memory_cmd->parsed()) {
      const BenchmarkDir work(mem_map, mem_force);
      if (!mem_dataset.empty()) {
        return return_cpu(mem_dataset, mem_keyframes, mem_landmarks, work.path(), mem_repeats);
      }
      return memory(mem_keyframes, mem_landmarks, work.path(), mem_resident);
    }
    if (learn_cmd->parsed()) {
      lo.refine = !no_refine;
      return learn(lo);
    }
    if (evaluate_cmd->parsed()) {
      return evaluate(e_dataset, e_trajectory, e_truth);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-replay: %s\n", e.what());
    return 1;
  }
  return 0;
}
