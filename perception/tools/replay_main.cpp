// homeward-replay: perception offline over a recorded dataset.
//   homeward-replay learn --dataset kitti:DIR|euroc:DIR --trajectory OUT.tum [--map MAPDIR]
//                         [--frames A:B[:STRIDE]] [--resize WxH] [--config FILE]
// Runs VO over the frames, writes the per-frame trajectory of the left camera in the first
// frame's coordinates (TUM: t tx ty tz qx qy qz qw, t in seconds), and ends with a summary.

#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/camera/stereo_source.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/trajectory_eval.hpp"
#include "homeward/perception/visual_odometry.hpp"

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
          const std::string& ground_truth, const std::string& map_dir) {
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
  constexpr std::size_t kResident = 8;
  std::optional<uint64_t> previous_vertex;
  std::vector<double> frame_ms;
  int n = 0;
  int keyframes = 0;
  int failures = 0;
  const long total = source->remaining();
  while (source->next(*frame)) {
    const int64_t t0 = monotonic_now_ns();
    const auto r = vo.process(*frame);
    frame_ms.push_back(static_cast<double>(monotonic_now_ns() - t0) / 1e6);
    const Transform T_first_frame = T_first_keyframe * r.T_frame_keyframe.inverse();
    if (r.new_keyframe) {
      T_first_keyframe = T_first_frame;
      ++keyframes;
      if (store) {
        const auto& kf = vo.keyframe();
        perception::Vertex v;
        v.id = kf.id;
        v.t_ns = kf.t_ns;
        v.privileged = true;
        v.landmark_count = kf.landmarks.size();
        v.location = store->append_vertex(v, kf.landmarks);
        v.landmarks = std::make_shared<const perception::StereoLandmarks>(kf.landmarks);
        graph.add_vertex(std::move(v));
        if (previous_vertex) {
          perception::Edge e;
          e.from = *previous_vertex;
          e.to = kf.id;
          e.T_to_from = vo.last_keyframe_edge();
          e.covariance = vo.last_keyframe_edge_covariance();
          store->append_edge(e);
          graph.add_edge(e);
        }
        previous_vertex = kf.id;
        std::set<uint64_t> keep;
        for (uint64_t id : graph.window(kf.id, static_cast<int>(kResident) - 1, 0)) {
          keep.insert(id);
        }
        perception::MemoryManager(graph, map_dir).keep_only(keep);
      }
    }
    failures += r.ok ? 0 : 1;
    estimate.push_back(T_first_frame);
    const Eigen::Quaterniond q = T_first_frame.quaternion();
    char line[256];
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n",
                  ns_to_seconds(frame->t_ns), T_first_frame.r().x(), T_first_frame.r().y(),
                  T_first_frame.r().z(), q.x(), q.y(), q.z(), q.w());
    trajectory << line;
    ++n;
    if (n % 50 == 0 || n == total) {
      std::fprintf(stderr, "\rhomeward-replay: frame %d/%ld, %d keyframes, %d inliers", n, total,
                   keyframes, r.inliers);
    }
  }
  if (!source->error().empty()) {
    throw std::runtime_error(source->error());
  }
  std::fprintf(stderr, "\n");
  double mean = 0.0;
  for (double v : frame_ms) {
    mean += v;
  }
  mean /= std::max<std::size_t>(1, frame_ms.size());
  std::printf("frames %d, keyframes %d, VO failures %d, mean frame time %.1f ms (p99 %.1f ms)\n", n,
              keyframes, failures, mean, percentile(frame_ms, 0.99));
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
    std::printf("drift: path %.1f m, end-point error %.3f m (%.2f%%), ATE RMSE %.3f m\n",
                d.path_length_m, d.end_error_m, d.end_drift_percent, d.ate_rmse_m);
  }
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
  learn_cmd->add_option("--ground-truth", ground_truth, "KITTI poses.txt to report drift against");
  CLI11_PARSE(app, argc, argv);
  try {
    if (learn_cmd->parsed()) {
      return learn(dataset, trajectory, frames, resize, config, ground_truth, map);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-replay: %s\n", e.what());
    return 1;
  }
  return 0;
}
