#include "homeward/perception/perception_process.hpp"

#include <cstdio>
#include <memory>
#include <optional>
#include <set>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/data_waiter.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"
#include "homeward/perception/map_store.hpp"
#include "homeward/perception/return_tracker.hpp"

namespace homeward::perception {

void PerceptionConfig::read(const ConfigNode& n) {
  n.read("map_dir", map_dir);
  vo.read(n.section("vo"));
  n.read("resident_keyframes", resident_keyframes);
  n.read("snapshot_window", snapshot_window);
}

void PerceptionConfig::validate(const ConfigNode& n) const {
  n.require(!map_dir.empty(), "map_dir", "must name a directory");
  vo.validate(n.section("vo"));
  n.require(resident_keyframes >= 2, "resident_keyframes", "must be at least 2");
  n.require(snapshot_window >= 1 &&
                snapshot_window <= static_cast<int>(ipc::LocalizationSnapshot::kMaxWindow),
            "snapshot_window", "must be in [1, 16]");
}

namespace {

bool return_state(ipc::ControlState s) {
  return s == ipc::ControlState::kReturn || s == ipc::ControlState::kHold ||
         s == ipc::ControlState::kHomeHover;
}

}  // namespace

int PerceptionProcess::run(const std::atomic<bool>& stop) {
  ipc::Subscriber<ipc::StereoFrame> frames(ipc::topics::kStereoFrame,
                                           ipc::SubscriberOptions{.queue_capacity = 2});
  ipc::Subscriber<ipc::VehicleState> vehicle(ipc::topics::kVehicleState,
                                             ipc::SubscriberOptions{.queue_capacity = 8});
  ipc::Subscriber<ipc::OperatorCommand> commands(ipc::topics::kOperatorCommand,
                                                 ipc::SubscriberOptions{.queue_capacity = 16});
  ipc::Publisher<ipc::LocalizationSnapshot> snapshots(ipc::topics::kLocalizationSnapshot);
  ipc::DataWaiter<ipc::StereoFrame> waiter(frames);

  VisualOdometry vo(config_.vo);
  PoseGraph graph;
  std::unique_ptr<MapStore> store;
  std::unique_ptr<ReturnTracker> tracker;
  ipc::VehicleState state;
  bool have_state = false;
  ipc::Phase phase = ipc::Phase::kIdle;
  std::optional<uint64_t> previous_vertex;
  uint64_t sequence = 0;
  int64_t tick = 0;

  auto keep = [&](const std::vector<uint64_t>& ids) {
    MemoryManager(graph, config_.map_dir).keep_only(std::set<uint64_t>(ids.begin(), ids.end()));
  };
  auto enter_return = [&] {
    if (phase == ipc::Phase::kReturn) {
      return;
    }
    store.reset();  // every record is on disk
    if (graph.vertex_count() == 0) {
      // A restart in the middle of a return: the map is on disk.
      const auto report = MapStore::load(config_.map_dir, graph, false);
      for (const auto& p : report.problems) {
        std::fprintf(stderr, "homeward-perception: map: %s\n", p.c_str());
      }
      std::fprintf(stderr, "homeward-perception: loaded %zu vertices from %s\n",
                   graph.vertex_count(), config_.map_dir.c_str());
    }
    tracker = std::make_unique<ReturnTracker>(graph, config_.map_dir, config_.vo);
    phase = ipc::Phase::kReturn;
  };

  while (!stop.load()) {
    ipc::OperatorCommand cmd;
    while (commands.take([&](const ipc::OperatorCommand& c) { cmd = c; })) {
      if (cmd.type == ipc::CommandType::kLearn && phase == ipc::Phase::kIdle) {
        phase = ipc::Phase::kLearn;
      } else if (cmd.type == ipc::CommandType::kReturn) {
        enter_return();
      }
    }
    if (vehicle.take_latest(state)) {
      have_state = true;
      if (state.control_state == ipc::ControlState::kLearn && phase == ipc::Phase::kIdle) {
        phase = ipc::Phase::kLearn;
      } else if (return_state(state.control_state)) {
        enter_return();
      }
    }
    if (!waiter.wait(100 * kNsPerMs)) {
      continue;
    }
    frames.take([&](const ipc::StereoFrame& frame) {
      tick += kNsPerSecond / 15;
      const VoResult r = vo.process(frame);
      const Keyframe& kf = vo.keyframe();
      const Transform T_sv = have_state ? ipc::from_msg(state.T_sensor_vehicle) : Transform();
      snapshots.publish([&](ipc::LocalizationSnapshot& s) {
        s.sequence = sequence++;
        s.image_t_ns = frame.t_ns;
        s.phase = phase;
        s.vo_ok = r.ok;
        s.vo_inliers = static_cast<uint32_t>(r.inliers);
        s.T_sensor_vehicle_leaf = ipc::to_msg(T_sv);
        if (phase == ipc::Phase::kLearn) {
          if (r.new_keyframe) {
            if (!store) {
              store = std::make_unique<MapStore>(config_.map_dir);
            }
            Vertex v;
            v.id = kf.id;
            v.t_ns = kf.t_ns;
            v.T_sensor_vehicle = T_sv;
            v.landmark_count = kf.landmarks.size();
            v.location = store->append_vertex(v, kf.landmarks);
            v.landmarks = std::make_shared<const StereoLandmarks>(kf.landmarks);
            graph.add_vertex(std::move(v));
            if (previous_vertex) {
              Edge e;
              e.from = *previous_vertex;
              e.to = kf.id;
              e.T_to_from = vo.last_keyframe_edge();
              e.covariance = vo.last_keyframe_edge_covariance();
              store->append_edge(e);
              graph.add_edge(e);
            }
            previous_vertex = kf.id;
            keep(graph.window(kf.id, config_.resident_keyframes - 1, 0));
          }
          s.trunk_vertex_id = kf.id;
          s.T_leaf_trunk = ipc::to_msg(r.new_keyframe ? Transform() : r.T_frame_keyframe);
          s.T_sensor_vehicle_trunk = ipc::to_msg(T_sv);
        } else if (phase == ipc::Phase::kReturn && tracker) {
          tracker->on_frame(r, vo, frame.calibration, tick);
          const LocalizationChain* chain = &tracker->chain();
          const int last_inliers = tracker->last_inliers();
          if (chain->initialised()) {
            const uint64_t trunk = chain->trunk();
            s.localized = chain->localized();
            s.trunk_vertex_id = trunk;
            s.T_leaf_trunk = ipc::to_msg(chain->T_leaf_trunk());
            const Matrix6d& cov = chain->covariance();
            for (int i = 0; i < 36; ++i) {
              s.covariance[i] = cov(i / 6, i % 6);
            }
            s.localization_inliers = static_cast<uint32_t>(last_inliers);
            s.consecutive_failures = chain->consecutive_failures();
            s.T_sensor_vehicle_trunk = ipc::to_msg(graph.vertex(trunk).T_sensor_vehicle);
            const Eigen::Vector3d v = chain->leaf_velocity_in_trunk();
            for (int i = 0; i < 3; ++i) {
              s.leaf_velocity_in_trunk_mps[i] = v[i];
            }
            // The route ahead on the way home: towards the first vertex.
            uint64_t id = trunk;
            double distance = 0.0;
            uint32_t count = 0;
            while (auto prev = graph.previous_privileged(id)) {
              const auto T_trunk_prev = graph.chain_transform(trunk, *prev);
              distance += graph.transform(*prev, id).value_or(Transform()).translation_norm();
              if (count < static_cast<uint32_t>(config_.snapshot_window) && T_trunk_prev) {
                s.window[count].id = *prev;
                s.window[count].T_trunk_vertex = ipc::to_msg(*T_trunk_prev);
                ++count;
              }
              id = *prev;
            }
            s.window_count = count;
            s.distance_to_start_m = distance;
          }
        }
        s.publish_t_ns = monotonic_now_ns();
      });
    });
  }
  return 0;
}

}  // namespace homeward::perception
