#pragma once
// The DroneCAN side of a 3-axis gimbal, as pure logic: it reads NodeStatus and
// camera_gimbal.Status frames into joint angles and health, and produces AngularCommand
// transfers (orientation in the body frame) at the control rate while a command is fresh, plus
// this node's own NodeStatus at 1 Hz, as every DroneCAN node must publish. With no fresh
// command it sends none, leaving the gimbal's own stabilisation in charge (the learn phase).
//
// Angles are ZYX Euler angles of the camera mount relative to the vehicle body in homeward's
// FLU convention (positive pitch tilts the camera down, positive yaw turns it left); DroneCAN's
// body frame is FRD, and the conversion happens here.

#include <linux/can.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "homeward/common/config.hpp"
#include "homeward/drivers/dronecan/transfer.hpp"

namespace homeward::drivers {

struct GimbalConfig {
  std::string bus = "ucan:/tmp/homeward-can0.sock";
  uint8_t node_id = 10;  // this companion computer's node id
  // The gimbal's own node id: only its NodeStatus and Status count. 0 is refused unless
  // learn_gimbal_node_id is set, which takes the id from the first Status for our gimbal_id
  // (NodeStatus is ignored until then: the flight controller's and the ESCs' NodeStatus must
  // never keep a dead gimbal online). Pinned by default (20, the bench's gimbal; set the
  // vehicle's): a node is not trusted for being the first one heard.
  uint8_t gimbal_node_id = 20;
  bool learn_gimbal_node_id = false;
  uint8_t gimbal_id = 0;
  uint8_t priority = 16;
  double command_rate_hz = 50.0;
  // The I/O thread: SCHED_FIFO at this priority (0: the default scheduler), below the loop's.
  int io_priority = 65;
  int io_cpu = -1;
  double command_max_age_s = 0.2;
  double offline_timeout_s = 3.0;  // DroneCAN NodeStatus OFFLINE_TIMEOUT_MS
  double status_timeout_s = 0.5;  // the attitude Status itself (10 Hz here): T_sensor_vehicle's age

  void read(const ConfigNode& node);
  void validate(const ConfigNode& node) const;
};

struct GimbalCommand {
  int64_t t_ns = 0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

struct GimbalState {
  int64_t t_ns = 0;
  bool online = false;           // NodeStatus seen within the offline timeout
  bool status_received = false;  // at least one Status since start
  bool status_fresh = false;     // a Status within status_timeout_s: the joints are current
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  int64_t last_status_ns = 0;
  int64_t last_node_status_ns = 0;
  uint8_t health = 0;
  uint8_t node_mode = 0;
  uint8_t gimbal_node_id = 0;
  uint64_t commands_sent = 0;
  dronecan::ReceiverStats receiver;
};

/// Joint angles (FLU) to the DroneCAN body-frame (FRD) quaternion (x, y, z, w), and back.
void joints_to_quaternion_xyzw(double roll, double pitch, double yaw, float* xyzw);
void quaternion_xyzw_to_joints(const float* xyzw, double& roll, double& pitch, double& yaw);

class GimbalLink {
 public:
  static constexpr std::size_t kMaxFramesOut = 2 * dronecan::kMaxFramesPerTransfer;

  explicit GimbalLink(const GimbalConfig& config);
  void on_frame(const can_frame& frame, int64_t now_ns);
  void set_command(const GimbalCommand& command) {
    command_ = command;
    has_command_ = true;
  }
  /// Frames due at now_ns into out (kMaxFramesOut). Returns how many.
  std::size_t produce(int64_t now_ns, can_frame* out);
  int64_t next_due_ns() const;
  GimbalState state(int64_t now_ns) const;

 private:
  GimbalConfig config_;
  dronecan::TransferReceiver receiver_;
  GimbalState state_;
  GimbalCommand command_;
  bool has_command_ = false;
  bool heard_node_ = false;
  uint8_t command_tid_ = 0;
  uint8_t status_tid_ = 0;
  int64_t next_command_ns_ = 0;
  int64_t next_node_status_ns_ = 0;
  int64_t start_ns_ = -1;
};

}  // namespace homeward::drivers
