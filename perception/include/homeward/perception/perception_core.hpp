#pragma once
// homeward-perception's per-frame logic, without I/O: a stereo frame and the newest vehicle
// state in, a LocalizationSnapshot out. The map is built or the live view localized against it
// as control decided (VehicleState.perception_mode), never on what the operator merely asked.
// The process shell (perception_process.cpp) feeds it from iceoryx; the bench's lockstep mode
// calls it directly on simulated time, so both fly the same code.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "homeward/common/config.hpp"
#include "homeward/common/stereo_camera.hpp"
#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/ipc/stereo_frame.hpp"
#include "homeward/ipc/vehicle_state.hpp"
#include "homeward/perception/checkpoint_writer.hpp"
#include "homeward/perception/durable_vertex_count.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/map_writer_lock.hpp"
#include "homeward/perception/pose_graph.hpp"
#include "homeward/perception/return_tracker.hpp"
#include "homeward/perception/vehicle_state_history.hpp"
#include "homeward/perception/visual_odometry.hpp"
#include "homeward/perception/windowed_refinement.hpp"

namespace homeward::perception {

/// Where the map lives unless configured: a state directory, which the product never wipes
/// ($XDG_STATE_HOME/homeward/map, else ~/.local/state/homeward/map, and /var/lib/homeward/map
/// for a service running as root).
std::string default_map_dir();

struct PerceptionConfig {
  std::string map_dir = default_map_dir();
  VoConfig vo;
  int resident_keyframes = 12;
  int snapshot_window = 16;  // upcoming privileged vertices in each snapshot (at most 16)
  // Localization and map loading in their own threads (the process); off, they run inline on
  // the frame's thread (the bench's deterministic lockstep mode).
  bool localization_thread = true;
  // The bench's deterministic threaded mode (with localization_thread): each localization applied
  // exactly this many frames after its keyframe, the loader and each refinement waited on.
  // -1 (the process): as they come. Not a setting of perception.yaml: the bench sets it.
  int result_latency_frames = -1;
  double checkpoint_period_s = 1.0;  // how often the return's progress is saved beside the map
  std::string flight_log_dir;        // a ULog file per run goes here; empty: none
  // The windowed bundle adjustment of the learn phase (its own thread; with
  // localization_thread off, each window is finished before the next keyframe is added, so
  // that the lockstep bench stays deterministic). Its edges replace VO's in the map.
  bool refine = true;
  WindowConfig refinement;

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

/// What one frame did, for logs and the bench's report.
struct FrameReport {
  VoResult vo;
  bool keyframe_localization = false;  // a return keyframe was localized against the map (try)
  bool localized = false;              // ... and succeeded
  int localization_inliers = 0;
  double localization_ms = 0.0;
  int localization_frames_late = 0;  // frames between the localized keyframe and this one
  double frame_ms = 0.0;             // VO, map or localization: the whole frame's work
  double store_ms = 0.0;             // of which writing map records (the page cache's share)
  // The same pixels as the frame before (a frozen camera or driver): not processed, and the
  // snapshot must not be published, since it would claim a fresh view that is not.
  bool duplicate = false;
};

class PerceptionCore {
 public:
  explicit PerceptionCore(const PerceptionConfig& config);
  ~PerceptionCore();

  const PerceptionConfig& config() const { return config_; }

  /// What control decided perception is to do (VehicleState.perception_mode; the tools call it
  /// directly): map starts a new route (the map already in map_dir is moved aside), or goes on
  /// with the one in progress; map after a return starts a route of its own; localize loads
  /// the map (from disk when none is in memory) and localizes from the next frame on.
  void set_mode(ipc::PerceptionMode mode);
  /// Goes on learning the route already in map_dir (a new session joined to its last vertex),
  /// as after a restart mid-learn; for tools that append to a map on purpose.
  void resume_learn() {
    if (phase_ == ipc::Phase::kIdle) {
      begin_learn(true);
    }
  }
  /// Takes map_dir's writer lock (MapWriterLock) now, if not yet held: a tool or the process
  /// calls it at start, so that a second writer is refused before it connects or reads a frame.
  /// Throws MapLockError. Without the lock (another process holds it, or the disk is
  /// read-only) no record is written: the map goes on in memory, counted as storage failures,
  /// and the return writes no checkpoints.
  void claim_map();
  /// Holds this lock instead of map_dir's own: a tool that writes a new map under a temporary
  /// name and renames it into place holds the final name's lock, taken before its checks and
  /// kept (shared) until the rename.
  void hold_map_lock(std::shared_ptr<MapWriterLock> lock) {
    map_lock_ = std::move(lock);
    map_lock_error_.clear();
  }
  /// The vehicle's state, and the mode control wants: perception follows it and nothing else.
  void on_vehicle_state(const ipc::VehicleState& state);

  /// One frame. Fills every field of the snapshot but publish_t_ns.
  FrameReport process(const ipc::StereoFrame& frame, ipc::LocalizationSnapshot& s);

  ipc::Phase phase() const { return phase_; }
  /// Map records that could not be written (disk full, I/O errors) since the start.
  uint64_t storage_failures() const { return storage_failures_; }
  /// Stored records that could not be read back during the return (corrupt, truncated).
  std::size_t unreadable_records() const;
  const PoseGraph& graph() const { return graph_; }
  /// Called on the map store's writer thread each time more of the map is durable.
  void set_durable_listener(std::function<void(const MapDurability&)> listener) {
    durable_listener_ = std::move(listener);
  }
  /// Waits for the refinement in flight and applies it (the end of a learn phase).
  void finish_refinement();
  /// Windowed refinements applied to the map, and their times in the refinement thread.
  const std::vector<double>& refinement_ms() const { return refinement_ms_; }
  /// The refinement thread's CPU time, all refinements applied so far together.
  double refinement_cpu_ms() const { return refinement_cpu_ms_; }

 private:
  void enter_return();
  // A learn after a return: this map is put away (it stays on disk, moved aside by the new
  // route's begin_learn) and the new route's map begins empty.
  void start_new_route();
  // A learn phase begins: a new route (the map already in map_dir is moved aside, never
  // deleted), or, when perception (re)started in the middle of one, the map on disk goes on.
  void begin_learn(bool resume);
  // The first keyframe after a restart mid-learn, joined to the last stored vertex.
  Edge resume_edge(uint64_t to, const StereoCamera& calibration);
  void learn(const VoResult& r, const StateAtImage& vehicle, const StereoCamera& calibration,
             ipc::LocalizationSnapshot& s);
  void refine(const std::shared_ptr<const StereoLandmarks>& landmarks,
              const StereoCamera& calibration);
  void apply_refinements();
  template <class Write>
  bool stored(const char* what, Write&& write);
  void fill_return(ipc::LocalizationSnapshot& s) const;
  void flush_backlog();
  void join_store_closer();
  // claim_map, reporting a failure once instead of throwing: true if the lock is held.
  bool try_claim_map();

  PerceptionConfig config_;
  std::shared_ptr<MapWriterLock> map_lock_;  // released last: after the store's last flush
  std::string map_lock_error_;               // why it is not held
  VisualOdometry vo_;
  PoseGraph graph_;
  MemoryManager learn_memory_;  // the newest vertices' landmarks in RAM while learning
  std::map<uint64_t, double> distance_from_start_;  // along the route, made when the return starts
  std::unique_ptr<MapStore> store_;
  // The learn's store, closed (its last flush joined) off the frame thread at the hand-over.
  std::thread store_closer_;
  std::unique_ptr<CheckpointWriter> checkpoints_;  // the return's, off the frame thread
  double store_ms_ = 0.0;                          // this frame's time in store_'s appends
  double refinement_cpu_ms_ = 0.0;  // the refinement thread's CPU, refinements applied so far
  std::function<void(const MapDurability&)> durable_listener_;
  DurableVertexCount durable_vertices_;  // for the snapshot: what of the map is on the disk
  std::unique_ptr<ReturnTracker> tracker_;
  std::unique_ptr<WindowedRefiner> refiner_;
  std::vector<double> refinement_ms_;
  VehicleStateHistory history_;
  static constexpr int64_t kStateGapWarning_ns = 100'000'000;  // five control periods
  bool state_gap_logged_ = false;
  ipc::Phase phase_ = ipc::Phase::kIdle;
  std::optional<uint64_t> previous_vertex_;
  std::optional<uint64_t> resume_vertex_;  // the stored map's last vertex after a restart
  bool heard_control_ = false;             // a VehicleState has arrived
  bool map_on_disk_ = false;               // map_dir holds a map (checked on each phase change)
  uint64_t sequence_ = 0;
  uint64_t storage_failures_ = 0;
  std::vector<uint64_t> unstored_vertices_;  // written when the disk takes writes again
  std::vector<Edge> unstored_edges_;
  bool backlog_cleared_logged_ = false;
  int64_t last_checkpoint_t_ns_ = 0;
  uint64_t last_image_hash_ = 0;
  uint64_t duplicates_ = 0;
};

}  // namespace homeward::perception
