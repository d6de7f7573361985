// homeward-replay: perception offline over a recorded dataset.
//   homeward-replay learn --dataset kitti:DIR|euroc:DIR --trajectory OUT.tum [--map MAPDIR]
//                         [--frames A:B[:STRIDE]] [--resize WxH] [--config FILE]
// Runs VO over the frames, writes the per-frame trajectory of the left camera in the first
// frame's coordinates (TUM: t tx ty tz qx qy qz qw, t in seconds), and ends with a summary.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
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

#include "homeward/common/clock.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/return_tracker.hpp"
#include "homeward/perception/trajectory_eval.hpp"
#include "homeward/perception/visual_odometry.hpp"
#include "homeward/perception/windowed_refinement.hpp"

using namespace homeward;

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

int learn(const std::string& dataset, const std::string& trajectory_path, const std::string& frames,
          const std::string& resize, const std::string& config_path,
          const std::string& ground_truth, const std::string& map_dir, bool refine) {
  drivers::SourceOptions options;
  if (!frames.empty()) {
    options.frames = drivers::parse_frame_range(frames);
  }
  if (!resize.empty()) {
    const auto x = resize.find('x');
    options.width = static_cast<uint16_t>(std::stoi(resize.substr(0, x)));
    options.height = static_cast<uint16_t>(std::stoi(resize.substr(x + 1)));
  }
  perception::VoConfig vo_config;
  if (!config_path.empty()) {
    vo_config = load_config<perception::VoConfig>(config_path, "vo");
  }
  auto source = drivers::open_stereo_source(dataset, options);
  perception::VisualOdometry vo(vo_config);
  std::ofstream trajectory(trajectory_path);
  if (!trajectory) {
    throw std::runtime_error(trajectory_path + ": cannot be written");
  }
  auto frame = std::make_unique<ipc::StereoFrame>();
  Transform T_first_keyframe;
  std::vector<Transform> estimate;
  // The map: every keyframe a privileged vertex, every keyframe step a privileged edge. Only
  // the newest few vertices keep their landmarks in RAM; the rest live in the store.
  std::unique_ptr<perception::MapStore> store;
  if (!map_dir.empty()) {
    store = std::make_unique<perception::MapStore>(map_dir);
  }
  perception::PoseGraph graph;
  constexpr std::size_t kResident = 12;
  std::optional<uint64_t> previous_vertex;
  std::unique_ptr<perception::WindowedRefiner> refiner;
  std::vector<std::pair<uint64_t, Transform>> frame_in_keyframe;  // for the refined trajectory
  std::vector<double> frame_times;
  int refinements = 0;
  long motion_landmarks = 0;
  long mono_inliers = 0;
  std::vector<double> refine_ms;
  auto apply_refinements = [&] {
    while (refiner) {
      auto result = refiner->take_result();
      if (!result) {
        break;
      }
      ++refinements;
      refine_ms.push_back(result->time_ms);
      for (const auto& re : result->edges) {
        const perception::Edge* old = graph.edge(re.from, re.to);
        if (old == nullptr) {
          continue;
        }
        perception::Edge e = *old;
        e.T_to_from = re.T_to_from;
        graph.add_edge(e);
        if (store) {
          store->append_edge(e);
        }
      }
    }
  };
  std::vector<double> frame_ms;
  int n = 0;
  int keyframes = 0;
  int failures = 0;
  const long total = source->remaining();
  while (source->next(*frame)) {
    const int64_t t0 = monotonic_now_ns();
    const auto r = vo.process(*frame);
    if (refine && !refiner) {
      refiner = std::make_unique<perception::WindowedRefiner>(perception::WindowConfig{},
                                                              frame->calibration);
    }
    frame_ms.push_back(static_cast<double>(monotonic_now_ns() - t0) / 1e6);
    const Transform T_first_frame = T_first_keyframe * r.T_frame_keyframe.inverse();
    if (r.new_keyframe) {
      T_first_keyframe = T_first_frame;
      ++keyframes;
      const auto& kf = vo.keyframe();
      auto shared_landmarks = std::make_shared<const perception::StereoLandmarks>(kf.landmarks);
      {
        perception::Vertex v;
        v.id = kf.id;
        v.t_ns = kf.t_ns;
        v.privileged = true;
        v.landmark_count = kf.landmarks.size();
        if (store) {
          v.location = store->append_vertex(v, kf.landmarks);
        }
        v.landmarks = shared_landmarks;
        graph.add_vertex(std::move(v));
        if (previous_vertex) {
          perception::Edge e;
          e.from = *previous_vertex;
          e.to = kf.id;
          e.T_to_from = vo.last_keyframe_edge();
          e.covariance = vo.last_keyframe_edge_covariance();
          if (store) {
            store->append_edge(e);
          }
          graph.add_edge(e);
        }
        if (refiner) {
          refiner->add_keyframe(perception::WindowKeyframe{
              kf.id, shared_landmarks, kf.matches_to_previous, vo.last_keyframe_edge(),
              vo.last_keyframe_edge_covariance()});
        }
        previous_vertex = kf.id;
        if (store) {
          const auto window = graph.window(kf.id, static_cast<int>(kResident) - 1, 0);
          perception::MemoryManager(graph, map_dir)
              .keep_only(std::set<uint64_t>(window.begin(), window.end()));
        }
      }
    }
    apply_refinements();
    failures += r.ok ? 0 : 1;
    motion_landmarks += r.motion_landmarks;
    mono_inliers += r.mono_inliers;
    frame_in_keyframe.emplace_back(vo.keyframe().id,
                                   r.new_keyframe ? Transform() : r.T_frame_keyframe);
    frame_times.push_back(ns_to_seconds(frame->t_ns));
    estimate.push_back(T_first_frame);
    ++n;
    if (n % 50 == 0 || n == total) {
      std::fprintf(stderr, "\rhomeward-replay: frame %d/%ld, %d keyframes, %d inliers", n, total,
                   keyframes, r.inliers);
    }
  }
  if (!source->error().empty()) {
    throw std::runtime_error(source->error());
  }
  if (refiner) {
    refiner->drain();
    apply_refinements();
  }
  // The trajectory on the refined map: keyframe poses from the graph's (refined) edges, each
  // frame placed by its VO estimate against its keyframe.
  std::map<uint64_t, Transform> T_first_kf;
  std::vector<Transform> refined_estimate;
  if (!graph.vertices().empty()) {
    uint64_t id = graph.vertices().begin()->first;
    T_first_kf[id] = Transform();
    while (auto next = graph.next_privileged(id)) {
      T_first_kf[*next] = T_first_kf[id] * graph.transform(*next, id)->inverse();
      id = *next;
    }
    for (std::size_t i = 0; i < frame_in_keyframe.size(); ++i) {
      const auto& [kf, T_frame_kf] = frame_in_keyframe[i];
      refined_estimate.push_back(T_first_kf.count(kf) ? T_first_kf[kf] * T_frame_kf.inverse()
                                                      : estimate[i]);
    }
  }
  // The trajectory written is what the stored map says: refined when refining, else VO's.
  perception::write_tum(trajectory, frame_times, refiner ? refined_estimate : estimate);
  std::fprintf(stderr, "\n");
  double mean = 0.0;
  for (double v : frame_ms) {
    mean += v;
  }
  mean /= std::max<std::size_t>(1, frame_ms.size());
  std::printf(
      "frames %d, keyframes %d, VO failures %d, frame time mean %.1f ms, median %.1f ms, "
      "p99 %.1f ms\n",
      n, keyframes, failures, mean, percentile(frame_ms, 0.5), percentile(frame_ms, 0.99));
  std::printf(
      "landmarks triangulated from motion: %.1f per keyframe; left-image-only inliers: "
      "%.1f per frame\n",
      keyframes > 0 ? static_cast<double>(motion_landmarks) / keyframes : 0.0,
      n > 0 ? static_cast<double>(mono_inliers) / n : 0.0);
  if (refiner) {
    std::printf("windowed refinement: %d runs, median %.1f ms, p99 %.1f ms\n", refinements,
                percentile(refine_ms, 0.5), percentile(refine_ms, 0.99));
  }
  if (store) {
    std::printf(
        "map %s: %zu vertices, %zu edges, %.1f KiB on disk, %zu vertices' landmarks in RAM\n",
        map_dir.c_str(), graph.vertex_count(), graph.edge_count(),
        static_cast<double>(store->bytes_written()) / 1024.0, graph.resident_landmark_vertices());
  }
  if (!ground_truth.empty()) {
    // Ground truth of the frames taken, in the first taken frame's coordinates.
    const auto all = perception::read_kitti_poses(ground_truth);
    std::vector<Transform> truth;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (options.frames.contains(i)) {
        truth.push_back(all[i]);
      }
    }
    const Transform T_first = truth.front().inverse();
    for (auto& T : truth) {
      T = T_first * T;
    }
    const auto d = perception::drift(estimate, truth);
    std::printf(
        "drift (VO, online): path %.1f m, end-point error %.3f m (%.2f%%), ATE RMSE %.3f m\n",
        d.path_length_m, d.end_error_m, d.end_drift_percent, d.ate_rmse_m);
    if (refiner) {
      const auto dr = perception::drift(refined_estimate, truth);
      std::printf("drift (refined map): end-point error %.3f m (%.2f%%), ATE RMSE %.3f m\n",
                  dr.end_error_m, dr.end_drift_percent, dr.ate_rmse_m);
    }
  }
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

// A long synthetic route through the store and the memory manager: keyframes with as many
// landmarks as real ones, only a window resident. Prints resident memory as the route grows.
int memory(int keyframes, int landmarks_per_keyframe, const std::string& map_dir, int resident) {
  perception::MapStore store(map_dir);
  perception::PoseGraph graph;
  perception::MemoryManager manager(graph, map_dir);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  const double start_rss = rss_mib();
  std::printf("%10s %12s %14s %16s\n", "keyframes", "route (km)", "resident MiB",
              "map on disk MiB");
  for (int k = 0; k < keyframes; ++k) {
    auto lm = std::make_shared<perception::StereoLandmarks>();
    lm->descriptors = cv::Mat(landmarks_per_keyframe, 32, CV_8U);
    cv::randu(lm->descriptors, 0, 255);
    for (int i = 0; i < landmarks_per_keyframe; ++i) {
      lm->points.emplace_back(u(rng), u(rng), 15.0 + u(rng));
      lm->covariances.push_back(Eigen::Matrix3d::Identity() * 0.01);
      lm->left_px.emplace_back(336.0 + u(rng), 188.0 + u(rng));
      lm->right_u.push_back(330.0 + u(rng));
      lm->octave.push_back(0);
    }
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
  // migrates the localisation window as the localiser does, counting the window's vertices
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
      // About as long as a keyframe's localisation takes on one core, so that the loader runs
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
        "resident; %d window vertices missing when the localiser needed them\n",
        keyframes, return_start_rss, peak_rss, rss_mib(),
        static_cast<unsigned long long>(stats.loads),
        static_cast<unsigned long long>(stats.evictions), stats.resident, missing);
  }
  std::filesystem::remove_all(map_dir);  // a benchmark's map, not worth keeping
  return 0;
}

// A second pass against a learned map: VO on the live frames, each live keyframe localised
// against the map around the chain's trunk, one CSV row per frame.
int return_pass(const std::string& dataset, const std::string& map_dir, const std::string& out_path,
                const std::string& frames, bool reverse, int window, double threaded_hz) {
  perception::PoseGraph graph;
  const auto report = perception::MapStore::load(map_dir, graph, false);
  for (const auto& problem : report.problems) {
    std::fprintf(stderr, "homeward-replay: map: %s\n", problem.c_str());
  }
  if (graph.vertex_count() == 0) {
    throw std::runtime_error(map_dir + ": no usable vertices in the map");
  }
  drivers::SourceOptions options;
  if (!frames.empty()) {
    options.frames = drivers::parse_frame_range(frames);
  }
  options.reverse = reverse;
  auto source = drivers::open_stereo_source(dataset, options);
  perception::VoConfig vo_config;
  perception::VisualOdometry vo(vo_config);
  perception::ReturnTrackerConfig tracker_config;
  tracker_config.localizer.window_before = window;
  tracker_config.localizer.window_after = window;
  // Inline by default: every keyframe is localised on the frame it arrives with, so the
  // figures do not depend on how fast this machine replays the frames. Threaded: as in the
  // perception process, with the frames paced at the camera's rate so that results arrive as
  // many frames late as they would in flight.
  tracker_config.background = threaded_hz > 0.0;
  perception::ReturnTracker tracker(graph, map_dir, vo_config, tracker_config);
  std::vector<double> localisation_ms;
  const perception::LocalizationChain& chain = tracker.chain();
  const uint64_t first_vertex = graph.vertices().begin()->first;
  std::ofstream out(out_path);
  if (!out) {
    throw std::runtime_error(out_path + ": cannot be written");
  }
  out << "t_ns,localized,trunk_id,trunk_t_ns,x,y,z,qx,qy,qz,qw,inliers,map_x,map_y,map_z,map_qx,"
         "map_qy,map_qz,map_qw\n";
  auto frame = std::make_unique<ipc::StereoFrame>();
  int n = 0;
  int localized_frames = 0;
  int64_t tick = 0;
  std::vector<double> frames_late;
  const int64_t period_ns =
      threaded_hz > 0.0 ? static_cast<int64_t>(1e9 / threaded_hz) : int64_t{0};
  int64_t next_wall = monotonic_now_ns();
  while (source->next(*frame)) {
    if (period_ns > 0) {
      next_wall += period_ns;
      const int64_t wait = next_wall - monotonic_now_ns();
      if (wait > 0) {
        std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
      }
    }
    tick += kNsPerSecond / 10;  // the chain sees time moving forward, whatever the order
    const auto r = vo.process(*frame);
    tracker.on_frame(r, vo, frame->calibration, tick);
    if (tracker.applied().arrived && !tracker.applied().placement) {
      localisation_ms.push_back(tracker.applied().ms);
      frames_late.push_back(tracker.applied().frames_late);
    }
    const int last_inliers = tracker.last_inliers();
    if (chain.initialised()) {
      const Transform T = chain.T_leaf_trunk();
      const Eigen::Quaterniond q = T.quaternion();
      const Transform T_first_leaf =
          graph.chain_transform(first_vertex, chain.trunk()).value_or(Transform()) * T.inverse();
      const Eigen::Quaterniond qm = T_first_leaf.quaternion();
      char line[512];
      std::snprintf(line, sizeof(line),
                    "%lld,%d,%llu,%lld,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%d,%.6f,%.6f,%.6f,%.9f,"
                    "%.9f,%.9f,%.9f\n",
                    static_cast<long long>(frame->t_ns), chain.localized() ? 1 : 0,
                    static_cast<unsigned long long>(chain.trunk()),
                    static_cast<long long>(graph.vertex(chain.trunk()).t_ns), T.r().x(), T.r().y(),
                    T.r().z(), q.x(), q.y(), q.z(), q.w(), last_inliers, T_first_leaf.r().x(),
                    T_first_leaf.r().y(), T_first_leaf.r().z(), qm.x(), qm.y(), qm.z(), qm.w());
      out << line;
      localized_frames += chain.localized() ? 1 : 0;
    } else {
      out << frame->t_ns << ",0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0,0,1\n";
    }
    ++n;
  }
  std::printf("frames %d, localised %d (%.1f%%), map of %zu vertices\n", n, localized_frames,
              n > 0 ? 100.0 * localized_frames / n : 0.0, graph.vertex_count());
  std::printf(
      "localisation per keyframe, window of %d vertices: median %.1f ms, p99 %.1f ms "
      "(%zu keyframes)\n",
      2 * window + 1, percentile(localisation_ms, 0.5), percentile(localisation_ms, 0.99),
      localisation_ms.size());
  if (tracker_config.background) {
    std::printf(
        "threaded at %.0f Hz: results %.0f frames late (median), %.0f at most; %llu keyframes "
        "skipped while the worker was busy\n",
        threaded_hz, percentile(frames_late, 0.5), percentile(frames_late, 1.0),
        static_cast<unsigned long long>(tracker.keyframes_skipped()));
  }
  const auto memory = tracker.memory_stats();
  std::printf(
      "return memory: %llu records loaded, %llu evicted, %zu resident at the end, %llu window "
      "vertices missing at localisation\n",
      static_cast<unsigned long long>(memory.loads),
      static_cast<unsigned long long>(memory.evictions), memory.resident,
      static_cast<unsigned long long>(memory.misses));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-replay: perception over recorded datasets"};
  app.require_subcommand(1);
  auto* learn_cmd = app.add_subcommand("learn", "VO over a dataset, writing the trajectory");
  std::string dataset, trajectory, frames, resize, config, map;
  learn_cmd->add_option("--dataset", dataset, "kitti:DIR or euroc:DIR")->required();
  learn_cmd->add_option("--trajectory", trajectory, "TUM trajectory to write")->required();
  learn_cmd->add_option("--map", map, "map directory to write");
  learn_cmd->add_option("--frames", frames, "frames A:B[:STRIDE]");
  learn_cmd->add_option("--resize", resize, "WIDTHxHEIGHT");
  learn_cmd->add_option("--config", config, "perception configuration (YAML, section vo)");
  std::string ground_truth;
  bool no_refine = false;
  learn_cmd->add_flag("--no-refine", no_refine, "VO only, without the windowed refinement");
  learn_cmd->add_option("--ground-truth", ground_truth, "KITTI poses.txt to report drift against");
  auto* memory_cmd = app.add_subcommand("memory", "resident memory over a long synthetic route");
  int mem_keyframes = 5000;
  int mem_landmarks = 400;
  int mem_resident = 12;
  std::string mem_map = "/tmp/homeward-memory-map";
  memory_cmd->add_option("--keyframes", mem_keyframes, "keyframes, 1 m apart");
  memory_cmd->add_option("--landmarks", mem_landmarks, "landmarks per keyframe");
  memory_cmd->add_option("--resident", mem_resident, "keyframes kept in RAM");
  memory_cmd->add_option("--map", mem_map, "map directory (replaced)");
  auto* return_cmd = app.add_subcommand("return", "localise a second pass against a learned map");
  std::string r_dataset, r_map, r_out, r_frames;
  bool r_reverse = false;
  return_cmd->add_option("--dataset", r_dataset, "kitti:DIR or euroc:DIR")->required();
  return_cmd->add_option("--map", r_map, "map directory from homeward-replay learn")->required();
  return_cmd->add_option("--out", r_out, "per-frame CSV to write")->required();
  return_cmd->add_option("--frames", r_frames, "frames A:B[:STRIDE]");
  return_cmd->add_flag("--reverse", r_reverse, "play the frames last first");
  int r_window = 3;
  return_cmd->add_option("--window", r_window, "privileged vertices either side of the trunk")
      ->check(CLI::Range(0, 20));
  double r_threaded_hz = 0.0;
  return_cmd
      ->add_option("--threaded", r_threaded_hz,
                   "localise in the worker thread, frames paced at this rate (Hz)")
      ->check(CLI::Range(1.0, 100.0));
  CLI11_PARSE(app, argc, argv);
  // Perception's frame pipeline is one thread by design (the refinement has its own): keep
  // OpenCV from spreading it over the cores, so that the timings are one core's.
  cv::setNumThreads(1);
  try {
    if (return_cmd->parsed()) {
      return return_pass(r_dataset, r_map, r_out, r_frames, r_reverse, r_window, r_threaded_hz);
    }
    if (memory_cmd->parsed()) {
      std::filesystem::remove_all(mem_map);
      return memory(mem_keyframes, mem_landmarks, mem_map, mem_resident);
    }
    if (learn_cmd->parsed()) {
      return learn(dataset, trajectory, frames, resize, config, ground_truth, map, !no_refine);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-replay: %s\n", e.what());
    return 1;
  }
  return 0;
}
