#include "homeward/control_rt/loop_sources.hpp"

#include "homeward/ipc/topics.hpp"

namespace homeward::control {

// Four snapshots queued: the loop takes the newest each cycle, perception publishes at the
// camera's rate, so more would only be older.
IpcSnapshotSource::IpcSnapshotSource()
    : sub_(ipc::topics::kLocalizationSnapshot, ipc::SubscriberOptions{.queue_capacity = 4}) {}

// The ground link's commands and heartbeats arrive in bursts at most a few per cycle.
IpcCommandSource::IpcCommandSource()
    : sub_(ipc::topics::kOperatorCommand, ipc::SubscriberOptions{.queue_capacity = 32}) {}

}  // namespace homeward::control
