#include "homeward/perception/perception_process.hpp"

#include <spdlog/spdlog.h>

#include <memory>

#include "homeward/common/clock.hpp"
#include "homeward/flightlog/flight_recorder.hpp"
#include "homeward/ipc/data_waiter.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"
#include "homeward/perception/perception_log.hpp"

namespace homeward::perception {

PerceptionProcess::PerceptionProcess(const PerceptionConfig& config)
    : config_(config), core_(config) {
  try {
    core_.claim_map();
  } catch (const MapLockError& e) {
    if (e.busy()) {
      throw;
    }
    spdlog::warn("perception: {}; the map is read, and nothing of it can be written", e.what());
  }
}

int PerceptionProcess::run(const std::atomic<bool>& stop) {
  ipc::Subscriber<ipc::StereoFrame> frames(ipc::topics::kStereoFrame,
                                           ipc::SubscriberOptions{.queue_capacity = 2});
  ipc::Subscriber<ipc::VehicleState> vehicle(ipc::topics::kVehicleState,
                                             ipc::SubscriberOptions{.queue_capacity = 8});
  ipc::Publisher<ipc::LocalizationSnapshot> snapshots(ipc::topics::kLocalizationSnapshot);
  ipc::DataWaiter<ipc::StereoFrame> waiter(frames);
  PerceptionCore& core = core_;
  const auto recorder = flightlog::FlightRecorder::start_in(
      config_.flight_log_dir, "homeward-perception", PerceptionLog::topics());
  std::unique_ptr<PerceptionLog> log;
  if (recorder) {
    log = std::make_unique<PerceptionLog>(*recorder);
    spdlog::info("perception: flight log {}", recorder->path());
  }

  while (!stop.load()) {
    ipc::VehicleState state;
    if (vehicle.take_latest(state)) {
      core.on_vehicle_state(state);
    }
    if (!waiter.wait(100 * kNsPerMs)) {
      continue;
    }
    frames.take([&](const ipc::StereoFrame& frame) {
      snapshots.publish([&](ipc::LocalizationSnapshot& s) {
        const FrameReport r = core.process(frame, s);
        s.publish_t_ns = monotonic_now_ns();
        if (log) {
          log->on_frame(r, s, s.publish_t_ns);
        }
        return !r.duplicate;  // a frozen camera's repeat is not news
      });
    });
  }
  if (recorder) {
    recorder->stop();
    spdlog::info("perception: flight log {}: {} records, {} dropped", recorder->path(),
                 recorder->written(), recorder->dropped());
  }
  return 0;
}

}  // namespace homeward::perception
