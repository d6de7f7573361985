#include "homeward/perception/perception_process.hpp"

#include "homeward/common/clock.hpp"
#include "homeward/ipc/data_waiter.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/publisher.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::perception {

int PerceptionProcess::run(const std::atomic<bool>& stop) {
  ipc::Subscriber<ipc::StereoFrame> frames(ipc::topics::kStereoFrame,
                                           ipc::SubscriberOptions{.queue_capacity = 2});
  ipc::Subscriber<ipc::VehicleState> vehicle(ipc::topics::kVehicleState,
                                             ipc::SubscriberOptions{.queue_capacity = 8});
  ipc::Subscriber<ipc::OperatorCommand> commands(ipc::topics::kOperatorCommand,
                                                 ipc::SubscriberOptions{.queue_capacity = 16});
  ipc::Publisher<ipc::LocalizationSnapshot> snapshots(ipc::topics::kLocalizationSnapshot);
  ipc::DataWaiter<ipc::StereoFrame> waiter(frames);
  PerceptionCore core(config_);

  while (!stop.load()) {
    while (commands.take([&](const ipc::OperatorCommand& c) { core.on_command(c.type); })) {
    }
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
        return !r.duplicate;  // a frozen camera's repeat is not news
      });
    });
  }
  return 0;
}

}  // namespace homeward::perception
