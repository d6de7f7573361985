#include "homeward/perception/perception_core.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <set>

#include <spdlog/spdlog.h>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/pose_msg.hpp"
#include "homeward/ipc/stereo_camera_msg.hpp"
#include "homeward/perception/map_localizer.hpp"
#include "homeward/perception/return_checkpoint.hpp"

namespace homeward::perception {

void PerceptionConfig::read(const ConfigNode& n) {
  n.read("map_dir", map_dir);
  vo.read(n.section("vo"));
  n.read("resident_keyframes", resident_keyframes);
  n.read("snapshot_window", snapshot_window);
  n.read("localization_thread", localization_thread);
  n.read("checkpoint_period_s", checkpoint_period_s);
  n.section("flight_log").read("dir", flight_log_dir);
  n.read("refine", refine);
  refinement.read(n.section("refinement"));
}

void PerceptionConfig::validate(const ConfigNode& n) const {
  n.require(!map_dir.empty(), "map_dir", "must name a directory");
  vo.validate(n.section("vo"));
  n.require(resident_keyframes >= 2, "resident_keyframes", "must be at least 2");
  n.require(snapshot_window >= 1 &&
                snapshot_window <= static_cast<int>(ipc::LocalizationSnapshot::kMaxWindow),
            "snapshot_window", "must be in [1, 16]");
  n.require(checkpoint_period_s > 0.0, "checkpoint_period_s", "must be positive");
  refinement.validate(n.section("refinement"));
}

PerceptionCore::PerceptionCore(const PerceptionConfig& config)
    : config_(config),
      vo_(config.vo),
      learn_memory_(graph_, config.map_dir),
      map_on_disk_(std::filesystem::exists(MapStore::segment_name(config.map_dir, 0))) {}

PerceptionCore::~PerceptionCore() {
  checkpoints_.reset();  // the last checkpoint posted is written
  join_store_closer();
}

void PerceptionCore::claim_map() {
  if (!map_lock_) {
    map_lock_ = std::make_shared<MapWriterLock>(config_.map_dir);
    map_lock_error_.clear();
  }
}

bool PerceptionCore::try_claim_map() {
  try {
    claim_map();
    return true;
  } catch (const MapLockError& e) {
    if (map_lock_error_.empty()) {
      spdlog::error("perception: {}; nothing of this map is written", e.what());
    }
    map_lock_error_ = e.what();
    return false;
  }
}

void PerceptionCore::join_store_closer() {
  if (store_closer_.joinable()) {
    store_closer_.join();
  }
}

std::size_t PerceptionCore::unreadable_records() const {
  return tracker_ ? tracker_->memory_problems().size() : 0;
}

void PerceptionCore::set_mode(ipc::PerceptionMode mode) {
  if (mode == ipc::PerceptionMode::kMap) {
    if (phase_ == ipc::Phase::kReturn) {
      start_new_route();
    } else if (phase_ == ipc::Phase::kIdle) {
      begin_learn(false);
    }
  } else if (mode == ipc::PerceptionMode::kLocalize) {
    enter_return();
  }
}

void PerceptionCore::on_vehicle_state(const ipc::VehicleState& state) {
  history_.push(state);
  if (!heard_control_ && state.perception_mode == ipc::PerceptionMode::kMap &&
      phase_ == ipc::Phase::kIdle) {
    // Mapping already when this process first hears of the vehicle: it was restarted in the
    // middle of the route, and the map on disk is this route's.
    begin_learn(true);
  } else {
    set_mode(state.perception_mode);
  }
  heard_control_ = true;
}

std::string default_map_dir() {
  if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg != nullptr && *xdg == '/') {
    return std::string(xdg) + "/homeward/map";
  }
  const char* home = std::getenv("HOME");
  if (geteuid() != 0 && home != nullptr && *home == '/') {
    return std::string(home) + "/.local/state/homeward/map";
  }
  return "/var/lib/homeward/map";
}

void PerceptionCore::begin_learn(bool resume) {
  phase_ = ipc::Phase::kLearn;
  const std::string& dir = config_.map_dir;
  if (!try_claim_map()) {
    return;  // another's map is neither moved aside nor appended to
  }
  map_on_disk_ = std::filesystem::exists(MapStore::segment_name(dir, 0));
  if (!map_on_disk_) {
    return;
  }
  if (!resume) {
    // Another route's map: kept beside the new one under its own name.
    char stamp[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof(stamp), "%Y%m%dT%H%M%S", std::gmtime(&now));
    std::string aside = dir + "." + stamp;
    for (int i = 1; std::filesystem::exists(aside); ++i) {
      aside = dir + "." + stamp + "-" + std::to_string(i);
    }
    std::error_code ec;
    std::filesystem::rename(dir, aside, ec);
    if (ec) {
      throw std::runtime_error(dir + " holds an earlier map that cannot be moved aside to " +
                               aside + ": " + ec.message());
    }
    spdlog::info("perception: a new route; the map already in {} is kept as {}", dir, aside);
    map_on_disk_ = false;
    return;
  }
  const auto report = MapStore::load(dir, graph_, false);
  for (const auto& p : report.problems) {
    spdlog::warn("perception: map: {}", p);
  }
  durable_vertices_.add_loaded(graph_.vertex_count());
  if (graph_.vertex_count() == 0) {
    return;
  }
  // The route's end: the last vertex of the privileged chain from the first.
  uint64_t last = graph_.vertices().begin()->first;
  while (auto next = graph_.next_privileged(last)) {
    last = *next;
  }
  resume_vertex_ = last;
  vo_.set_next_keyframe_id(graph_.vertices().rbegin()->first + 1);
  spdlog::info(
      "perception: restarted during learn: {} vertices loaded from {}; the route goes on from "
      "vertex {}",
      graph_.vertex_count(), dir, last);
}

Edge PerceptionCore::resume_edge(uint64_t to, const StereoCamera& calibration) {
  const uint64_t from = *resume_vertex_;
  const Vertex& a = graph_.vertex(from);
  const Vertex& b = graph_.vertex(to);
  Edge e;
  e.from = from;
  e.to = to;
  // The autopilot's GPS-aided navigation says how far the vehicle flew while perception was
  // down: T_to_from = T_sv(to) T_local_vehicle(to)^-1 T_local_vehicle(from) T_sv(from)^-1.
  std::optional<Transform> navigation;
  if (a.T_local_vehicle && b.T_local_vehicle) {
    navigation = b.T_sensor_vehicle * b.T_local_vehicle->inverse() * *a.T_local_vehicle *
                 a.T_sensor_vehicle.inverse();
  }
  // Then the live keyframe is localized against the route's last vertices from there.
  const auto window = graph_.window(from, 3, 0);
  MemoryManager(graph_, config_.map_dir)
      .keep_only(std::set<uint64_t>(window.begin(), window.end()));
  MapLocalizer localizer(config_.vo, LocalizerConfig{3, 0, 20});
  const Keyframe& kf = vo_.keyframe();
  const VoResult r = localizer.localize(graph_, from, kf.landmarks, kf.mono, calibration,
                                        navigation.value_or(Transform()), graph_landmarks(graph_));
  const char* how = nullptr;
  if (r.ok) {
    e.T_to_from = r.T_frame_keyframe;
    e.covariance = r.covariance;
    how = "localized against the map";
  } else if (navigation) {
    // GPS: about a metre in position, a few degrees in attitude ([rho; phi] order).
    e.T_to_from = *navigation;
    e.covariance = Matrix6d::Identity();
    e.covariance.bottomRightCorner<3, 3>() *= 0.003;
    how = "from the autopilot's navigation (not localized)";
  } else {
    // Nothing joins the sessions: an edge the return cannot trust (its sigma gate holds there).
    e.covariance = Matrix6d::Identity() * 1e4;
    how = "unknown: a break in the route";
  }
  spdlog::info("perception: vertex {} joined to vertex {}, {:.1f} m apart, {} ({} inliers)", to,
               from, e.T_to_from.translation_norm(), how, r.inliers);
  return e;
}

void PerceptionCore::start_new_route() {
  tracker_.reset();  // its threads joined before the graph they read goes
  checkpoints_.reset();
  join_store_closer();  // the returned route's map is whole on disk before it is moved aside
  refiner_.reset();
  graph_ = PoseGraph{};
  durable_vertices_.reset();
  learn_memory_.forget();
  vo_.restart();
  previous_vertex_.reset();
  resume_vertex_.reset();
  distance_from_start_.clear();
  last_checkpoint_t_ns_ = 0;
  if (!unstored_vertices_.empty() || !unstored_edges_.empty()) {
    spdlog::error(
        "perception: {} vertices and {} edges of the returned route never reached {} (storage "
        "failed); that map is incomplete on disk",
        unstored_vertices_.size(), unstored_edges_.size(), config_.map_dir);
  }
  unstored_vertices_.clear();
  unstored_edges_.clear();
  spdlog::info("perception: a learn after the return: a new route, with a map of its own");
  begin_learn(false);
}

void PerceptionCore::enter_return() {
  if (phase_ == ipc::Phase::kReturn) {
    return;
  }
  finish_refinement();
  flush_backlog();
  if (store_) {
    // Every record is written; the store's last fdatasync (50-500 ms on eMMC) is joined by a
    // thread of its own, not by the frame thread at the moment the return needs it most.
    join_store_closer();
    store_closer_ = std::thread([closing = std::move(store_)]() mutable { closing.reset(); });
  }
  std::optional<uint64_t> checkpoint;
  if (graph_.vertex_count() == 0) {
    // A restart in the middle of a return: the map is on disk, and where the return had got
    // to beside it.
    const auto report = MapStore::load(config_.map_dir, graph_, false);
    for (const auto& p : report.problems) {
      spdlog::warn("perception: map: {}", p);
    }
    durable_vertices_.add_loaded(graph_.vertex_count());
    checkpoint = read_return_checkpoint(config_.map_dir);
    spdlog::info("perception: loaded {} vertices from {}; {}", graph_.vertex_count(),
                 config_.map_dir,
                 checkpoint ? "the return had reached vertex " + std::to_string(*checkpoint) +
                                  ", searching from there"
                            : std::string("no return checkpoint, searching the whole route"));
  }
  // Distance along the route from its first vertex, once: the snapshot's distance home.
  distance_from_start_.clear();
  if (graph_.vertex_count() > 0) {
    uint64_t id = graph_.vertices().begin()->first;
    while (auto prev = graph_.previous_privileged(id)) {
      id = *prev;  // the first vertex of the chain
    }
    double along = 0.0;
    distance_from_start_[id] = along;
    while (auto next = graph_.next_privileged(id)) {
      along += graph_.transform(*next, id).value_or(Transform()).translation_norm();
      distance_from_start_[*next] = along;
      id = *next;
    }
  }
  ReturnTrackerConfig tc;
  tc.background = config_.localization_thread;
  tc.result_latency_frames = config_.result_latency_frames;
  tracker_ = std::make_unique<ReturnTracker>(graph_, config_.map_dir, config_.vo, tc);
  if (try_claim_map()) {
    checkpoints_ = std::make_unique<CheckpointWriter>(config_.map_dir);
  }
  if (previous_vertex_) {
    // The return starts where the learn phase ended: the last vertices learned, and VO's
    // keyframe is the last of them unless a new route or a restart came between.
    tracker_->set_hint(*previous_vertex_, 4, 0);
    if (vo_.has_keyframe() && vo_.keyframe().id == *previous_vertex_) {
      tracker_->start_at(*previous_vertex_);
    }
  } else if (checkpoint) {
    // Since the checkpoint the vehicle has flown on for up to a period, in either direction
    // if it was holding.
    tracker_->set_hint(*checkpoint, 8, 8);
  }
  phase_ = ipc::Phase::kReturn;
}

// A failed write (disk full, I/O error) loses nothing: the store cuts its segment back to the
// last whole record, and the vertex stays in memory with its landmarks resident (the memory
// manager evicts only what is safely on disk), so the return can still use it.
template <class Write>
bool PerceptionCore::stored(const char* what, Write&& write) {
  try {
    if (!map_lock_ && !try_claim_map()) {
      throw std::runtime_error(map_lock_error_);
    }
    if (!store_) {
      join_store_closer();
      store_ = std::make_unique<MapStore>(config_.map_dir, [this](const MapDurability& d) {
        durable_vertices_.on_durable(d);
        if (durable_listener_) {
          durable_listener_(d);
        }
      });
    }
    const int64_t t0 = monotonic_now_ns();
    write();
    store_ms_ += static_cast<double>(monotonic_now_ns() - t0) / 1e6;
    return true;
  } catch (const std::exception& e) {
    if (storage_failures_++ == 0) {
      spdlog::error("perception: map storage failed ({}): {}; the map goes on in memory", what,
                    e.what());
    }
    return false;
  }
}

void PerceptionCore::learn(const VoResult& r, const StateAtImage& vehicle,
                           const StereoCamera& calibration, ipc::LocalizationSnapshot& s) {
  const Keyframe& kf = vo_.keyframe();
  if (r.new_keyframe) {
    Vertex v;
    v.id = kf.id;
    v.t_ns = kf.t_ns;
    v.T_sensor_vehicle = vehicle.T_sensor_vehicle;
    if (vehicle.T_local_vehicle) {
      v.T_local_vehicle = *vehicle.T_local_vehicle;
    }
    v.landmark_count = kf.landmarks.size();
    // What could not be written before goes first, once the disk takes writes again, so that
    // the map on disk ends up whole (the loader joins edges to vertices in any order).
    flush_backlog();
    const bool vertex_stored =
        stored("vertex", [&] { v.location = store_->append_vertex(v, kf.landmarks); });
    if (vertex_stored) {
      durable_vertices_.on_stored(v.location);
    }
    auto landmarks = std::make_shared<const StereoLandmarks>(kf.landmarks);
    v.landmarks = landmarks;
    graph_.add_vertex(std::move(v));
    if (!vertex_stored) {
      unstored_vertices_.push_back(kf.id);
    }
    if (previous_vertex_ || resume_vertex_) {
      Edge e;
      if (previous_vertex_) {
        e.from = *previous_vertex_;
        e.to = kf.id;
        e.T_to_from = vo_.last_keyframe_edge();
        e.covariance = vo_.last_keyframe_edge_covariance();
      } else {
        e = resume_edge(kf.id, calibration);
      }
      if (!stored("edge", [&] { store_->append_edge(e); })) {
        unstored_edges_.push_back(e);
      }
      graph_.add_edge(e);
    }
    if (config_.refine) {
      refine(landmarks, calibration);
    }
    previous_vertex_ = kf.id;
    const auto ids = graph_.window(kf.id, config_.resident_keyframes - 1, 0);
    // Nothing is evicted that the store writing it has not reported durable.
    const MapDurability durable = store_ ? store_->durability() : MapDurability{};
    learn_memory_.keep_only(std::set<uint64_t>(ids.begin(), ids.end()),
                            store_ ? &durable : nullptr);
  }
  apply_refinements();
  s.trunk_vertex_id = kf.id;
  s.T_leaf_trunk = ipc::to_msg(r.new_keyframe ? Transform() : r.T_frame_keyframe);
  s.T_sensor_vehicle_trunk = ipc::to_msg(vehicle.T_sensor_vehicle);
}

void PerceptionCore::refine(const std::shared_ptr<const StereoLandmarks>& landmarks,
                            const StereoCamera& calibration) {
  if (!refiner_) {
    refiner_ = std::make_unique<WindowedRefiner>(config_.refinement, calibration);
  }
  if (!config_.localization_thread || config_.result_latency_frames >= 0) {
    // Deterministic: the window before this keyframe is finished and applied first (it ran
    // while the frames between the two keyframes were processed).
    refiner_->drain();
    apply_refinements();
  }
  const Keyframe& kf = vo_.keyframe();
  refiner_->add_keyframe(WindowKeyframe{kf.id, landmarks, kf.matches_to_previous,
                                        vo_.last_keyframe_edge(),
                                        vo_.last_keyframe_edge_covariance()});
}

void PerceptionCore::apply_refinements() {
  while (refiner_) {
    auto result = refiner_->take_result();
    if (!result) {
      return;
    }
    refinement_ms_.push_back(result->time_ms);
    refinement_cpu_ms_ += result->cpu_ms;
    for (const auto& re : result->edges) {
      const Edge* old = graph_.edge(re.from, re.to);
      if (old == nullptr) {
        continue;
      }
      // A later record of the same edge replaces the earlier when the map is loaded.
      Edge e = *old;
      e.T_to_from = re.T_to_from;
      graph_.add_edge(e);
      if (!stored("refined edge", [&] { store_->append_edge(e); })) {
        unstored_edges_.push_back(e);
      }
    }
  }
}

void PerceptionCore::finish_refinement() {
  if (refiner_) {
    refiner_->refine_pending();
    refiner_->drain();
    apply_refinements();
  }
}

void PerceptionCore::flush_backlog() {
  while (!unstored_vertices_.empty()) {
    Vertex& v = graph_.vertex(unstored_vertices_.front());
    if (!v.landmarks ||
        !stored("vertex", [&] { v.location = store_->append_vertex(v, *v.landmarks); })) {
      return;
    }
    durable_vertices_.on_stored(v.location);
    unstored_vertices_.erase(unstored_vertices_.begin());
  }
  while (!unstored_edges_.empty()) {
    const Edge e = unstored_edges_.front();
    if (!stored("edge", [&] { store_->append_edge(e); })) {
      return;
    }
    unstored_edges_.erase(unstored_edges_.begin());
  }
  if (storage_failures_ > 0 && !backlog_cleared_logged_) {
    spdlog::info("perception: map storage recovered; the backlog is on disk");
    backlog_cleared_logged_ = true;
  }
}

namespace {

// The speed the learn flew from vertex `to` to vertex `from` (the graph's two keyframes and the
// transform between them): the stretch's length over the time between them. 0 where they are
// not apart in time (a map written without times).
double learned_speed_mps(const PoseGraph& graph, uint64_t from, uint64_t to,
                         const Transform& T_from_to) {
  const int64_t dt_ns = graph.vertex(from).t_ns - graph.vertex(to).t_ns;
  return dt_ns > 0 ? T_from_to.translation_norm() / ns_to_seconds(dt_ns) : 0.0;
}

}  // namespace

void PerceptionCore::fill_return(ipc::LocalizationSnapshot& s) const {
  const LocalizationChain& chain = tracker_->chain();
  if (!chain.initialised()) {
    return;
  }
  const uint64_t trunk = chain.trunk();
  s.placed = 1;
  s.localized = chain.localized();
  s.trunk_vertex_id = trunk;
  s.T_leaf_trunk = ipc::to_msg(chain.T_leaf_trunk());
  const Matrix6d& cov = chain.covariance();
  for (int i = 0; i < 36; ++i) {
    s.covariance[i] = cov(i / 6, i % 6);
  }
  s.localization_inliers = static_cast<uint32_t>(tracker_->last_inliers());
  s.consecutive_failures = chain.consecutive_failures();
  s.T_sensor_vehicle_trunk = ipc::to_msg(graph_.vertex(trunk).T_sensor_vehicle);
  const Eigen::Vector3d v = chain.leaf_velocity_in_trunk();
  for (int i = 0; i < 3; ++i) {
    s.leaf_velocity_in_trunk_mps[i] = v[i];
  }
  // The route ahead on the way home: towards the first vertex, a window's worth of steps
  // (O(window) per frame, however long the route); the distance left from the table made once.
  Transform T_trunk_cur;
  uint64_t id = trunk;
  uint32_t count = 0;
  while (count < static_cast<uint32_t>(config_.snapshot_window)) {
    const auto prev = graph_.previous_privileged(id);
    const auto T_cur_prev = prev ? graph_.transform(id, *prev) : std::nullopt;
    if (!T_cur_prev) {
      break;
    }
    T_trunk_cur = T_trunk_cur * *T_cur_prev;
    s.window[count].id = *prev;
    s.window[count].T_trunk_vertex = ipc::to_msg(T_trunk_cur);
    s.window[count].learned_speed_mps = learned_speed_mps(graph_, id, *prev, *T_cur_prev);
    ++count;
    id = *prev;
  }
  s.window_count = count;
  const auto d = distance_from_start_.find(trunk);
  s.distance_to_start_m = d != distance_from_start_.end() ? d->second : 0.0;
}

FrameReport PerceptionCore::process(const ipc::StereoFrame& frame, ipc::LocalizationSnapshot& s) {
  const int64_t t0 = monotonic_now_ns();
  FrameReport report;
  // A sparse hash of both images: sensor noise makes two real exposures differ in almost every
  // pixel, so equal hashes mean the same buffer again.
  uint64_t hash = 1469598103934665603ull;
  const uint32_t n = frame.pixels();
  for (uint32_t i = 0; i < n; i += 61) {
    hash = (hash ^ frame.left[i]) * 1099511628211ull;
    hash = (hash ^ frame.right[i]) * 1099511628211ull;
  }
  if (hash == last_image_hash_) {
    report.duplicate = true;
    if (duplicates_++ % 15 == 0) {
      spdlog::warn(
          "perception: frame {} repeats the last one's pixels (frozen camera?); not "
          "processed",
          frame.sequence);
    }
    s = ipc::LocalizationSnapshot{};
    return report;
  }
  last_image_hash_ = hash;
  store_ms_ = 0.0;
  report.vo = vo_.process(frame);
  const VoResult& r = report.vo;
  // The camera mount and navigation at the image's exposure, not the newest message's.
  const StateAtImage vehicle = history_.at(frame.t_ns);
  if (vehicle.valid && vehicle.gap_ns > kStateGapWarning_ns && !state_gap_logged_) {
    spdlog::warn(
        "perception: frame {} is {:.0f} ms from the nearest vehicle state; its camera mount is "
        "the nearest one's",
        frame.sequence, static_cast<double>(vehicle.gap_ns) / 1e6);
    state_gap_logged_ = true;
  }
  const Transform& T_sv = vehicle.T_sensor_vehicle;
  s = ipc::LocalizationSnapshot{};
  s.sequence = sequence_++;
  s.image_t_ns = frame.t_ns;
  s.phase = phase_;
  s.map_vertex_count = static_cast<uint32_t>(graph_.vertex_count());
  s.map_on_disk = map_on_disk_ ? 1 : 0;
  s.map_vertices_durable = static_cast<uint32_t>(durable_vertices_.count());
  s.map_storage_failed = storage_failures_ > 0 ? 1 : 0;
  s.vo_ok = r.ok;
  s.vo_inliers = static_cast<uint32_t>(r.inliers);
  s.T_sensor_vehicle_leaf = ipc::to_msg(T_sv);
  if (phase_ == ipc::Phase::kLearn) {
    learn(r, vehicle, ipc::stereo_camera(frame), s);
  } else if (phase_ == ipc::Phase::kReturn && tracker_) {
    const bool was_initialised = tracker_->chain().initialised();
    tracker_->on_frame(r, vo_, ipc::stereo_camera(frame), frame.t_ns);
    const AppliedLocalization& a = tracker_->applied();
    if (a.arrived) {
      report.keyframe_localization = true;
      report.localized = a.ok;
      report.localization_inliers = a.inliers;
      report.localization_ms = a.ms;
      report.localization_frames_late = a.frames_late;
      s.localization_attempt = a.ok ? 1 : 2;
    }
    if (!was_initialised && tracker_->chain().initialised() && !a.arrived) {
      spdlog::info(
          "perception: the return starts at the route's last vertex {}, on VO until the "
          "first localization",
          tracker_->chain().trunk());
    } else if (!was_initialised && tracker_->chain().initialised()) {
      spdlog::info("perception: placed on the route at vertex {} ({} inliers, search {:.0f} ms)",
                   tracker_->chain().trunk(), a.inliers, a.ms);
    }
    fill_return(s);
    if (checkpoints_ && tracker_->chain().localized() &&
        frame.t_ns - last_checkpoint_t_ns_ >=
            static_cast<int64_t>(config_.checkpoint_period_s * 1e9)) {
      checkpoints_->post(tracker_->chain().trunk());
      last_checkpoint_t_ns_ = frame.t_ns;
    }
    // A dead-reckoned frame is not a localized one: control's watchdog starts counting.
    s.localized = s.localized && r.ok;
  }
  report.frame_ms = static_cast<double>(monotonic_now_ns() - t0) / 1e6;
  report.store_ms = store_ms_;
  return report;
}

}  // namespace homeward::perception
