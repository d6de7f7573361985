#pragma once
// Where the control loop's messages come from: perception's newest LocalizationSnapshot and the
// operator's commands. homeward-control and homeward-rtbench read them from iceoryx
// (IpcSnapshotSource, IpcCommandSource); the lockstep bench from its simulated processes on
// the simulated clock (hil/lockstep_ports.hpp). One ControlLoopBody runs on either.
// Implementations are wait-free and allocation-free after construction.

#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/ipc/operator_command.hpp"
#include "homeward/ipc/subscriber.hpp"

namespace homeward::control {

class SnapshotSource {
 public:
  virtual ~SnapshotSource() = default;
  /// The newest snapshot that arrived since the last call (older ones dropped); false: none.
  virtual bool take_latest(ipc::LocalizationSnapshot& out) = 0;
};

class CommandSource {
 public:
  virtual ~CommandSource() = default;
  /// The oldest command not yet taken; false: none. A kNone command is a ground heartbeat.
  virtual bool take(ipc::OperatorCommand& out) = 0;
};

class IpcSnapshotSource final : public SnapshotSource {
 public:
  IpcSnapshotSource();
  bool take_latest(ipc::LocalizationSnapshot& out) override { return sub_.take_latest(out); }

 private:
  ipc::Subscriber<ipc::LocalizationSnapshot> sub_;
};

class IpcCommandSource final : public CommandSource {
 public:
  IpcCommandSource();
  bool take(ipc::OperatorCommand& out) override {
    return sub_.take([&](const ipc::OperatorCommand& c) { out = c; });
  }

 private:
  ipc::Subscriber<ipc::OperatorCommand> sub_;
};

}  // namespace homeward::control
