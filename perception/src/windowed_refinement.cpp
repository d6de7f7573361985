#include "homeward/perception/windowed_refinement.hpp"

#include <ceres/ceres.h>

#include <numeric>

#include "homeward/common/clock.hpp"
#include "homeward/perception/stereo_reprojection.hpp"

namespace homeward::perception {

void WindowConfig::read(const ConfigNode& n) {
  n.read("window", window);
  n.read("max_iterations", max_iterations);
  n.read("cauchy_scale", cauchy_scale);
  n.read("pixel_sigma_px", pixel_sigma_px);
  n.read("min_shared_landmarks", min_shared_landmarks);
  n.read("every_keyframes", every_keyframes);
}

void WindowConfig::validate(const ConfigNode& n) const {
  n.require(window >= 2 && window <= 30, "window", "must be in [2, 30] keyframes");
  n.require(max_iterations >= 1, "max_iterations", "must be at least 1");
  n.require(cauchy_scale > 0.0, "cauchy_scale", "must be > 0");
  n.require(pixel_sigma_px > 0.0, "pixel_sigma_px", "must be > 0");
  n.require(every_keyframes >= 1 && every_keyframes < window, "every_keyframes",
            "must be in [1, window): each step must lie in some refined window");
}

namespace {

// Stereo reprojection of a free landmark (in the window's first frame) into keyframe k, with
// the analytic Jacobians of stereo_reprojection.hpp.
class BaReprojection final : public ceres::SizedCostFunction<3, 4, 3, 3> {
 public:
  BaReprojection(const StereoMeasurement& m, const ipc::StereoCalibration& c) : m_(m), c_(c) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    stereo_reprojection(x[0], x[1], x[2], m_, c_, r, J != nullptr ? J[0] : nullptr,
                        J != nullptr ? J[1] : nullptr, J != nullptr ? J[2] : nullptr);
    return true;
  }

 private:
  StereoMeasurement m_;
  ipc::StereoCalibration c_;
};

// The same, observed in the fixed first keyframe (identity pose).
class BaReprojectionFixed final : public ceres::SizedCostFunction<3, 3> {
 public:
  BaReprojectionFixed(const StereoMeasurement& m, const ipc::StereoCalibration& c) : m_(m), c_(c) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    stereo_reprojection_in_camera(x[0], m_, c_, r, J != nullptr ? J[0] : nullptr);
    return true;
  }

 private:
  StereoMeasurement m_;
  ipc::StereoCalibration c_;
};

// A relative-pose prior between consecutive keyframes, for steps VO could not link by shared
// landmarks: T_b_a = T_b_0 T_a_0^-1 should equal the measurement.
struct RelativePosePrior {
  RelativePosePrior(const Transform& T_b_a, double sigma_t, double sigma_r)
      : q_meas_(T_b_a.quaternion()), t_meas_(T_b_a.r()), wt_(1.0 / sigma_t), wr_(1.0 / sigma_r) {}
  template <class T>
  bool operator()(const T* qa, const T* ta, const T* qb, const T* tb, T* r) const {
    const Eigen::Quaternion<T> Qa(qa[3], qa[0], qa[1], qa[2]);
    const Eigen::Quaternion<T> Qb(qb[3], qb[0], qb[1], qb[2]);
    const Eigen::Matrix<T, 3, 1> Ta(ta[0], ta[1], ta[2]);
    const Eigen::Matrix<T, 3, 1> Tb(tb[0], tb[1], tb[2]);
    const Eigen::Quaternion<T> q_ba = Qb * Qa.conjugate();
    const Eigen::Matrix<T, 3, 1> t_ba = Tb - q_ba * Ta;
    const Eigen::Quaternion<T> dq = q_ba * q_meas_.cast<T>().conjugate();
    for (int i = 0; i < 3; ++i) {
      r[i] = (t_ba[i] - T(t_meas_[i])) * T(wt_);
    }
    r[3] = T(2.0) * dq.x() * T(wr_);
    r[4] = T(2.0) * dq.y() * T(wr_);
    r[5] = T(2.0) * dq.z() * T(wr_);
    return true;
  }
  Eigen::Quaterniond q_meas_;
  Eigen::Vector3d t_meas_;
  double wt_, wr_;
};

int find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

}  // namespace

WindowResult refine_window(const std::vector<WindowKeyframe>& w, const ipc::StereoCalibration& cal,
                           const WindowConfig& cfg) {
  WindowResult result;
  const int64_t t0 = monotonic_now_ns();
  const double cpu0 = thread_cpu_ms();
  const std::size_t K = w.size();
  if (K < 2) {
    return result;
  }
  // Initial poses T_k_0 by chaining the VO edges.
  std::vector<Transform> T_k_0(K);
  for (std::size_t k = 1; k < K; ++k) {
    T_k_0[k] = w[k].T_this_previous * T_k_0[k - 1];
  }
  // Tracks: union-find over (keyframe, landmark) through the VO matches.
  std::vector<std::size_t> base(K + 1, 0);
  for (std::size_t k = 0; k < K; ++k) {
    base[k + 1] = base[k] + w[k].landmarks->size();
  }
  std::vector<int> parent(base[K]);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> shared(K, 0);
  for (std::size_t k = 1; k < K; ++k) {
    for (const auto& [i_prev, i_this] : w[k].matches_to_previous) {
      const int a = find(parent, static_cast<int>(base[k - 1]) + i_prev);
      const int b = find(parent, static_cast<int>(base[k]) + i_this);
      parent[static_cast<std::size_t>(b)] = a;
      ++shared[k];
    }
  }
  std::vector<int> members(base[K], 0);
  for (std::size_t g = 0; g < base[K]; ++g) {
    ++members[static_cast<std::size_t>(find(parent, static_cast<int>(g)))];
  }
  // Parameters.
  std::vector<std::array<double, 4>> q(K);
  std::vector<std::array<double, 3>> t(K);
  for (std::size_t k = 0; k < K; ++k) {
    const Eigen::Quaterniond qk = T_k_0[k].quaternion();
    q[k] = {qk.x(), qk.y(), qk.z(), qk.w()};
    t[k] = {T_k_0[k].r().x(), T_k_0[k].r().y(), T_k_0[k].r().z()};
  }
  std::vector<std::array<double, 3>> points(base[K]);
  std::vector<double*> point_blocks;
  std::vector<bool> initialised(base[K], false);
  ceres::Problem::Options popts;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popts);
  ceres::CauchyLoss loss(cfg.cauchy_scale);
  ceres::EigenQuaternionManifold quaternion_manifold;
  for (std::size_t k = 0; k < K; ++k) {
    const auto& lm = *w[k].landmarks;
    for (std::size_t i = 0; i < lm.size(); ++i) {
      const std::size_t g = base[k] + i;
      const auto root = static_cast<std::size_t>(find(parent, static_cast<int>(g)));
      if (members[root] < 2) {
        continue;  // seen once: constrains nothing
      }
      if (!initialised[root]) {
        const Eigen::Vector3d p0 = T_k_0[k].inverse() * lm.points[i];
        points[root] = {p0.x(), p0.y(), p0.z()};
        initialised[root] = true;
        ++result.tracks;
      }
      const StereoMeasurement m{lm.left_px[i].x(), lm.left_px[i].y(), lm.right_u[i],
                                cfg.pixel_sigma_px * std::pow(1.2, lm.octave[i]), lm.stereo(i)};
      if (k == 0) {
        problem.AddResidualBlock(new BaReprojectionFixed(m, cal), &loss, points[root].data());
      } else {
        problem.AddResidualBlock(new BaReprojection(m, cal), &loss, q[k].data(), t[k].data(),
                                 points[root].data());
      }
      point_blocks.push_back(points[root].data());
      ++result.observations;
    }
  }
  for (std::size_t k = 1; k < K; ++k) {
    if (shared[k] < cfg.min_shared_landmarks) {
      const double st =
          std::sqrt(std::max(1e-6, w[k].covariance.topLeftCorner<3, 3>().trace() / 3));
      const double sr =
          std::sqrt(std::max(1e-8, w[k].covariance.bottomRightCorner<3, 3>().trace() / 3));
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RelativePosePrior, 6, 4, 3, 4, 3>(
                                   new RelativePosePrior(w[k].T_this_previous, st, sr)),
                               nullptr, q[k - 1].data(), t[k - 1].data(), q[k].data(), t[k].data());
    }
  }
  for (std::size_t k = 1; k < K; ++k) {
    if (problem.HasParameterBlock(q[k].data())) {
      problem.SetManifold(q[k].data(), &quaternion_manifold);
    }
  }
  if (problem.NumResidualBlocks() == 0) {
    return result;
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  // The Schur complement's elimination order given outright, landmarks first and poses last,
  // instead of Ceres searching the problem's graph for an independent set on every window.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* point : point_blocks) {
    ordering->AddElementToGroup(point, 0);
  }
  for (std::size_t k = 1; k < K; ++k) {
    if (problem.HasParameterBlock(q[k].data())) {
      ordering->AddElementToGroup(q[k].data(), 1);
      ordering->AddElementToGroup(t[k].data(), 1);
    }
  }
  options.linear_solver_ordering = ordering;
  options.max_num_iterations = cfg.max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  if (summary.IsSolutionUsable()) {
    std::vector<Transform> refined(K);
    for (std::size_t k = 1; k < K; ++k) {
      refined[k] = Transform(Eigen::Quaterniond(q[k][3], q[k][0], q[k][1], q[k][2]),
                             Eigen::Vector3d(t[k][0], t[k][1], t[k][2]));
    }
    for (std::size_t k = 1; k < K; ++k) {
      result.edges.push_back(
          RefinedEdge{w[k - 1].id, w[k].id, refined[k] * refined[k - 1].inverse()});
    }
  }
  result.time_ms = static_cast<double>(monotonic_now_ns() - t0) / 1e6;
  result.cpu_ms = thread_cpu_ms() - cpu0;
  return result;
}

WindowedRefiner::WindowedRefiner(const WindowConfig& config,
                                 const ipc::StereoCalibration& calibration)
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
