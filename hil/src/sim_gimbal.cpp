#include "homeward/hil/sim_gimbal.hpp"

#include "homeward/common/clock.hpp"
#include "homeward/drivers/dronecan/messages.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"

namespace homeward::hil {

namespace dc = drivers::dronecan;

SimGimbal::SimGimbal(GimbalModel& model, uint8_t node_id, uint8_t gimbal_id)
    : model_(model), node_id_(node_id), gimbal_id_(gimbal_id) {
  receiver_.accept(dc::AngularCommand::kId, dc::AngularCommand::kSignature);
}

void SimGimbal::receive(const can_frame& frame, int64_t now_ns) {
  dc::Transfer t;
  if (!receiver_.on_frame(frame, now_ns, t) || t.data_type_id != dc::AngularCommand::kId) {
    return;
  }
  dc::AngularCommand cmd;
  if (!cmd.deserialize(t.payload.data(), t.length) || cmd.gimbal_id != gimbal_id_ ||
      cmd.mode != dc::AngularCommand::kModeOrientationBodyFrame) {
    return;
  }
  GimbalJoints j;
  drivers::quaternion_xyzw_to_joints(cmd.quaternion_xyzw.data(), j.roll, j.pitch, j.yaw);
  model_.command(j, ns_to_seconds(now_ns));
  ++commands_;
}

void SimGimbal::transmit(int64_t now_ns, std::vector<can_frame>& out) {
  if (start_ns_ < 0) {
    start_ns_ = now_ns;
  }
  if (silent_) {
    return;
  }
  uint8_t payload[32];
  auto send = [&](uint16_t id, uint64_t signature, uint8_t& tid, std::size_t len) {
    const auto frames = dc::encode_transfer(16, id, node_id_, tid, signature, payload, len);
    tid = static_cast<uint8_t>((tid + 1) & 0x1F);
    out.insert(out.end(), frames.frames.begin(), frames.frames.begin() + frames.count);
  };
  if (now_ns >= next_node_status_ns_) {
    dc::NodeStatus ns;
    ns.uptime_sec = static_cast<uint32_t>((now_ns - start_ns_) / kNsPerSecond);
    ns.health = dc::NodeStatus::kHealthOk;
    ns.mode = dc::NodeStatus::kModeOperational;
    send(dc::NodeStatus::kId, dc::NodeStatus::kSignature, node_status_tid_, ns.serialize(payload));
    next_node_status_ns_ = now_ns + kNsPerSecond;
  }
  if (now_ns >= next_status_ns_ && !status_silent_) {
    dc::GimbalStatus s;
    s.gimbal_id = gimbal_id_;
    s.mode = dc::AngularCommand::kModeOrientationBodyFrame;
    const GimbalJoints& j = model_.joints();
    drivers::joints_to_quaternion_xyzw(j.roll, j.pitch, j.yaw,
                                       s.camera_orientation_in_body_frame_xyzw.data());
    send(dc::GimbalStatus::kId, dc::GimbalStatus::kSignature, status_tid_, s.serialize(payload));
    next_status_ns_ = now_ns + kNsPerSecond / 10;
  }
}

}  // namespace homeward::hil
