#pragma once
// The bench's gimbal as a DroneCAN node, through the drivers' transfer codec: it publishes
// uavcan.protocol.NodeStatus at 1 Hz and uavcan.equipment.camera_gimbal.Status at 10 Hz (its
// joints as a body-frame quaternion), and takes AngularCommand (body-frame orientation) as the
// joints' target. It drives a GimbalModel.

#include <cstdint>
#include <vector>

#include "homeward/drivers/can/can_transport.hpp"
#include "homeward/drivers/dronecan/transfer.hpp"
#include "homeward/hil/gimbal_model.hpp"

namespace homeward::hil {

class SimGimbal {
 public:
  SimGimbal(GimbalModel& model, uint8_t node_id = 20, uint8_t gimbal_id = 0);

  void receive(const can_frame& frame, int64_t now_ns);
  /// Frames due at now_ns, appended to out.
  void transmit(int64_t now_ns, std::vector<can_frame>& out);
  /// Fault injection: a node that stops talking (power loss, a broken cable).
  void set_silent(bool silent) { silent_ = silent; }
  /// Fault injection: the attitude Status stops while NodeStatus goes on (a hung IMU task).
  void set_status_silent(bool silent) { status_silent_ = silent; }
  uint64_t commands_received() const { return commands_; }
  const drivers::dronecan::ReceiverStats& receiver_stats() const { return receiver_.stats(); }

 private:
  GimbalModel& model_;
  uint8_t node_id_;
  uint8_t gimbal_id_;
  drivers::dronecan::TransferReceiver receiver_;
  uint8_t node_status_tid_ = 0;
  uint8_t status_tid_ = 0;
  int64_t next_node_status_ns_ = 0;
  int64_t next_status_ns_ = 0;
  int64_t start_ns_ = -1;
  uint64_t commands_ = 0;
  bool silent_ = false;
  bool status_silent_ = false;
};

}  // namespace homeward::hil
