#include "homeward/perception/windowed_refinement.hpp"

#include <numeric>

#include "homeward/common/clock.hpp"
#include "homeward/perception/bundle_adjustment.hpp"
#include "homeward/perception/ceres_reference.hpp"

namespace homeward::perception {

void WindowConfig::read(const ConfigNode& n) {
  n.read("solver", solver);
  n.read("window", window);
  n.read("max_iterations", max_iterations);
  n.read("cauchy_scale", cauchy_scale);
  n.read("pixel_sigma_px", pixel_sigma_px);
  n.read("min_shared_landmarks", min_shared_landmarks);
  n.read("every_keyframes", every_keyframes);
}

void WindowConfig::validate(const ConfigNode& n) const {
  n.require(solver == "schur" || solver == "ceres", "solver", "must be schur or ceres");
  n.require(solver != "ceres" || ceres_available(), "solver",
            "ceres: this build has no Ceres (install libceres-dev and rebuild)");
  n.require(window >= 2 && window <= 30, "window", "must be in [2, 30] keyframes");
  n.require(max_iterations >= 1, "max_iterations", "must be at least 1");
  n.require(cauchy_scale > 0.0, "cauchy_scale", "must be > 0");
  n.require(pixel_sigma_px > 0.0, "pixel_sigma_px", "must be > 0");
  n.require(every_keyframes >= 1 && every_keyframes < window, "every_keyframes",
            "must be in [1, window): each step must lie in some refined window");
}

namespace {

int find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

// T_k_0 by chaining the VO edges, and the tracks: union-find over (keyframe, landmark) through
// the VO matches. shared[k] counts the matches of step k - 1 -> k.
struct Tracks {
  std::vector<Transform> T_k_0;
  std::vector<std::size_t> base;  // (keyframe k, landmark i) is element base[k] + i
  std::vector<int> parent;
  std::vector<int> members;  // per root: how many (keyframe, landmark) elements it joins
  std::vector<int> shared;
};

Tracks join_tracks(const std::vector<WindowKeyframe>& w) {
  const std::size_t K = w.size();
  Tracks t;
  t.T_k_0.resize(K);
  for (std::size_t k = 1; k < K; ++k) {
    t.T_k_0[k] = w[k].T_this_previous * t.T_k_0[k - 1];
  }
  t.base.assign(K + 1, 0);
  for (std::size_t k = 0; k < K; ++k) {
    t.base[k + 1] = t.base[k] + w[k].landmarks->size();
  }
  t.parent.resize(t.base[K]);
  std::iota(t.parent.begin(), t.parent.end(), 0);
  t.shared.assign(K, 0);
  for (std::size_t k = 1; k < K; ++k) {
    for (const auto& [i_prev, i_this] : w[k].matches_to_previous) {
      const int a = find(t.parent, static_cast<int>(t.base[k - 1]) + i_prev);
      const int b = find(t.parent, static_cast<int>(t.base[k]) + i_this);
      t.parent[static_cast<std::size_t>(b)] = a;
      ++t.shared[k];
    }
  }
  t.members.assign(t.base[K], 0);
  for (std::size_t g = 0; g < t.base[K]; ++g) {
    ++t.members[static_cast<std::size_t>(find(t.parent, static_cast<int>(g)))];
  }
  return t;
}

BundleSolver bundle_solver(const std::string& name) {
  return name == "ceres" ? BundleSolver::kCeres : BundleSolver::kSchur;
}

}  // namespace

BundleProblem window_problem(const std::vector<WindowKeyframe>& w, const WindowConfig& cfg) {
  BundleProblem problem;
  const std::size_t K = w.size();
  if (K < 2) {
    return problem;
  }
  Tracks t = join_tracks(w);
  problem.T_k_0 = t.T_k_0;
  std::vector<int> point_of_root(t.base[K], -1);
  for (std::size_t k = 0; k < K; ++k) {
    const auto& lm = *w[k].landmarks;
    for (std::size_t i = 0; i < lm.size(); ++i) {
      const auto root = static_cast<std::size_t>(find(t.parent, static_cast<int>(t.base[k] + i)));
      if (t.members[root] < 2) {
        continue;  // seen once: constrains nothing
      }
      if (point_of_root[root] < 0) {
        point_of_root[root] = static_cast<int>(problem.points.size());
        problem.points.push_back(t.T_k_0[k].inverse() * lm.points[i]);
      }
      const StereoMeasurement m{lm.left_px[i].x(), lm.left_px[i].y(), lm.right_u[i],
                                cfg.pixel_sigma_px * std::pow(1.2, lm.octave[i]), lm.stereo(i)};
      problem.observations.push_back({static_cast<int>(k), point_of_root[root], m});
    }
  }
  for (std::size_t k = 1; k < K; ++k) {
    if (t.shared[k] < cfg.min_shared_landmarks) {
      const double st =
          std::sqrt(std::max(1e-6, w[k].covariance.topLeftCorner<3, 3>().trace() / 3));
      const double sr =
          std::sqrt(std::max(1e-8, w[k].covariance.bottomRightCorner<3, 3>().trace() / 3));
      problem.priors.push_back(
          {static_cast<int>(k - 1), static_cast<int>(k), w[k].T_this_previous, st, sr});
    }
  }
  return problem;
}

WindowResult refine_window(const std::vector<WindowKeyframe>& w, const StereoCamera& cal,
                           const WindowConfig& cfg) {
  WindowResult result;
  const int64_t t0 = monotonic_now_ns();
  const double cpu0 = thread_cpu_ms();
  if (w.size() < 2) {
    return result;
  }
  BundleProblem problem = window_problem(w, cfg);
  result.tracks = static_cast<int>(problem.points.size());
  result.observations = static_cast<int>(problem.observations.size());
  if (problem.observations.empty() && problem.priors.empty()) {
    return result;
  }
  BundleOptions options;
  options.solver = bundle_solver(cfg.solver);
  options.max_iterations = cfg.max_iterations;
  options.cauchy_scale = cfg.cauchy_scale;
  const BundleSummary summary = solve_bundle_adjustment(problem, cal, options);
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  if (summary.usable) {
    for (std::size_t k = 1; k < w.size(); ++k) {
      result.edges.push_back(
          RefinedEdge{w[k - 1].id, w[k].id, problem.T_k_0[k] * problem.T_k_0[k - 1].inverse()});
    }
  }
  result.time_ms = static_cast<double>(monotonic_now_ns() - t0) / 1e6;
  result.cpu_ms = thread_cpu_ms() - cpu0;
  return result;
}

WindowedRefiner::WindowedRefiner(const WindowConfig& config, const StereoCamera& calibration)
    : config_(config), calibration_(calibration), thread_([this] { run(); }) {}

WindowedRefiner::~WindowedRefiner() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void WindowedRefiner::add_keyframe(WindowKeyframe keyframe) {
  window_.push_back(std::move(keyframe));
  while (static_cast<int>(window_.size()) > config_.window) {
    window_.pop_front();
  }
  if (window_.size() < 2 || ++unrefined_ < config_.every_keyframes) {
    return;
  }
  queue_window();
}

void WindowedRefiner::queue_window() {
  unrefined_ = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.emplace_back(window_.begin(), window_.end());
  }
  cv_.notify_all();
}

std::optional<WindowResult> WindowedRefiner::take_result() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (results_.empty()) {
    return std::nullopt;
  }
  WindowResult r = std::move(results_.front());
  results_.pop_front();
  return r;
}

void WindowedRefiner::refine_pending() {
  if (unrefined_ > 0 && window_.size() >= 2) {
    queue_window();
  }
}

void WindowedRefiner::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return jobs_.empty() && !busy_; });
}

void WindowedRefiner::run() {
  for (;;) {
    std::vector<WindowKeyframe> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (stop_) {
        return;
      }
      // Only the newest window matters: older queued ones are superseded by it.
      job = std::move(jobs_.back());
      jobs_.clear();
      busy_ = true;
    }
    WindowResult r = refine_window(job, calibration_, config_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      results_.push_back(std::move(r));
      busy_ = false;
    }
    cv_.notify_all();
  }
}

}  // namespace homeward::perception
