#include "homeward/perception/localization_worker.hpp"

#include <algorithm>
#include <map>

#include "homeward/common/clock.hpp"

namespace homeward::perception {

namespace {

// A placement is taken without trying the rest of the route once a candidate has this many
// times the minimum inliers: a wrong place does not find hundreds of consistent matches.
constexpr int kStrongPlacementFactor = 3;
// Neighbours of a strong candidate tried as well: the best of them is the closest vertex.
constexpr int kPlacementNeighbours = 2;

}  // namespace

LocalizationWorker::LocalizationWorker(const PoseGraph& graph, ReturnMemory& memory,
                                       const VoConfig& vo, const LocalizerConfig& config,
                                       bool background)
    : graph_(graph), memory_(memory), localizer_(vo, config) {
  if (background) {
    thread_ = std::thread([this] { thread_main(); });
  }
}

LocalizationWorker::~LocalizationWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);  // so the thread cannot miss the wake-up
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
  }
}

bool LocalizationWorker::idle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !running_ && !job_ && !result_;
}

void LocalizationWorker::submit(LocalizationJob job) {
  if (!thread_.joinable()) {
    LocalizationResult r = run(job);
    std::lock_guard<std::mutex> lock(mutex_);
    result_ = std::move(r);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = std::move(job);
  }
  wake_.notify_one();
}

std::optional<LocalizationResult> LocalizationWorker::take() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<LocalizationResult> r = std::move(result_);
  result_.reset();
  return r;
}

void LocalizationWorker::wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return stop_ || (!running_ && !job_); });
}

void LocalizationWorker::thread_main() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait(lock, [&] { return stop_.load() || job_.has_value(); });
    if (stop_) {
      break;
    }
    const LocalizationJob job = std::move(*job_);
    job_.reset();
    running_ = true;
    lock.unlock();
    LocalizationResult r = run(job);
    lock.lock();
    running_ = false;
    result_ = std::move(r);
    done_.notify_all();
  }
  done_.notify_all();
}

LocalizationResult LocalizationWorker::run(const LocalizationJob& job) {
  const int64_t t0 = monotonic_now_ns();
  LocalizationResult r = job.kind == LocalizationJob::Kind::kTrack ? track(job) : place(job);
  r.kind = job.kind;
  r.twig = job.twig;
  r.ms = static_cast<double>(monotonic_now_ns() - t0) / 1e6;
  return r;
}

LocalizationResult LocalizationWorker::track(const LocalizationJob& job) {
  LocalizationResult out;
  // A window vertex the loader has not brought in yet (the first window after a placement, or
  // a loader that fell behind) is read here, on the critical path: counted as a miss.
  const auto lookup = [&](uint64_t id) {
    if (auto resident = memory_.resident(id)) {
      return resident;
    }
    memory_.count_miss();
    return memory_.read_now(id);
  };
  const VoResult r = localizer_.localize(graph_, job.trunk, job.landmarks, job.mono,
                                         job.calibration, job.prior_T_twig_trunk, lookup);
  out.ok = r.ok;
  out.vertex = job.trunk;
  out.T_twig_vertex = r.T_frame_keyframe;
  out.covariance = r.covariance;
  out.inliers = r.ok ? r.inliers : 0;
  return out;
}

LocalizationResult LocalizationWorker::place(const LocalizationJob& job) {
  LocalizationResult best;
  // Each candidate against its immediate neighbourhood (one vertex either side): the records
  // are read for the search and dropped after it, so the search does not grow the cache.
  std::map<uint64_t, std::shared_ptr<const StereoLandmarks>> read;
  auto attempt = [&](uint64_t id) {
    if (stop_ || !graph_.has_vertex(id)) {
      return;
    }
    const auto window = graph_.window(id, 1, 1);
    for (auto it = read.begin(); it != read.end();) {
      it = std::find(window.begin(), window.end(), it->first) == window.end() ? read.erase(it)
                                                                              : std::next(it);
    }
    const auto lookup = [&](uint64_t v) {
      auto& slot = read[v];
      if (!slot) {
        slot = memory_.read_now(v);
      }
      return slot;
    };
    const StereoLandmarks map = localizer_.migrate(graph_, id, 1, 1, lookup);
    const VoResult r =
        localizer_.localize(map, job.landmarks, job.mono, job.calibration, Transform());
    ++best.vertices_tried;
    if (r.ok && r.inliers > best.inliers) {
      best.ok = true;
      best.vertex = id;
      best.T_twig_vertex = r.T_frame_keyframe;
      best.covariance = r.covariance;
      best.inliers = r.inliers;
    }
  };
  const std::size_t near = std::min(job.near, job.candidates.size());
  for (std::size_t i = 0; i < near; ++i) {
    attempt(job.candidates[i]);
  }
  if (best.ok) {
    return best;
  }
  const int strong = kStrongPlacementFactor * localizer_.config().min_inliers;
  for (std::size_t i = near; i < job.candidates.size() && !stop_; ++i) {
    attempt(job.candidates[i]);
    if (best.ok && best.inliers >= strong) {
      const uint64_t found = best.vertex;
      for (uint64_t id : graph_.window(found, kPlacementNeighbours, kPlacementNeighbours)) {
        if (id != found) {
          attempt(id);
        }
      }
      break;
    }
  }
  return best;
}

}  // namespace homeward::perception
