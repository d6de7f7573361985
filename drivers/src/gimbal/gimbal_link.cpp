#include "homeward/drivers/gimbal/gimbal_link.hpp"

#include <Eigen/Geometry>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"
#include "homeward/drivers/dronecan/messages.hpp"

namespace homeward::drivers {

using namespace dronecan;

namespace {
const Eigen::Matrix3d kFluFromFrd = Eigen::Vector3d(1, -1, -1).asDiagonal();
}  // namespace

void GimbalConfig::read(const ConfigNode& n) {
  n.read("bus", bus);
  n.read_byte("node_id", node_id, 1, 127);
  n.read_byte("gimbal_node_id", gimbal_node_id, 0, 127);
  n.read("learn_gimbal_node_id", learn_gimbal_node_id);
  n.read("status_timeout_s", status_timeout_s);
  n.read_byte("gimbal_id", gimbal_id, 0, 255);
  n.read_byte("priority", priority, 0, 31);
  n.read("command_rate_hz", command_rate_hz);
  n.read("io_priority", io_priority);
  n.read("io_cpu", io_cpu);
  n.read("command_max_age_s", command_max_age_s);
  n.read("offline_timeout_s", offline_timeout_s);
}

void GimbalConfig::validate(const ConfigNode& n) const {
  n.require(gimbal_node_id != 0 || learn_gimbal_node_id, "gimbal_node_id",
            "must be the gimbal's DroneCAN node id (1-127); 0 only with learn_gimbal_node_id: "
            "true, which takes it from the gimbal's first Status");
  n.require(status_timeout_s > 0.0 && status_timeout_s <= offline_timeout_s, "status_timeout_s",
            "must be in (0, offline_timeout_s]");
  n.require(io_priority >= 0 && io_priority <= 99, "io_priority", "must be 0 (normal) to 99");
  n.require(command_rate_hz > 0.0 && command_rate_hz <= 1000.0, "command_rate_hz",
            "must be in (0, 1000] Hz");
  n.require(offline_timeout_s > 0.0, "offline_timeout_s", "must be > 0");
  n.require(command_max_age_s > 0.0, "command_max_age_s", "must be > 0");
}

void joints_to_quaternion_xyzw(double roll, double pitch, double yaw, float* xyzw) {
  const Eigen::Matrix3d C_flu = rotation_from_euler(Euler{roll, pitch, yaw});
  const Eigen::Quaterniond q(kFluFromFrd * C_flu * kFluFromFrd);
  xyzw[0] = static_cast<float>(q.x());
  xyzw[1] = static_cast<float>(q.y());
  xyzw[2] = static_cast<float>(q.z());
  xyzw[3] = static_cast<float>(q.w());
}

void quaternion_xyzw_to_joints(const float* xyzw, double& roll, double& pitch, double& yaw) {
  Eigen::Quaterniond q(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
  if (q.norm() < 1e-6) {
    q = Eigen::Quaterniond::Identity();
  }
  const Eigen::Matrix3d C_flu = kFluFromFrd * q.normalized().toRotationMatrix() * kFluFromFrd;
  const Euler e = euler_from_rotation(C_flu);
  roll = e.roll;
  pitch = e.pitch;
  yaw = e.yaw;
}

GimbalLink::GimbalLink(const GimbalConfig& config) : config_(config) {
  receiver_.accept(NodeStatus::kId, NodeStatus::kSignature);
  receiver_.accept(GimbalStatus::kId, GimbalStatus::kSignature);
  state_.gimbal_node_id = config.gimbal_node_id;
}

void GimbalLink::on_frame(const can_frame& frame, int64_t now_ns) {
  Transfer t;
  if (!receiver_.on_frame(frame, now_ns, t) || t.source_node == config_.node_id) {
    return;
  }
  if (t.data_type_id == GimbalStatus::kId) {
    GimbalStatus s;
    if (!s.deserialize(t.payload.data(), t.length) || s.gimbal_id != config_.gimbal_id) {
      return;
    }
    if (state_.gimbal_node_id == 0 && config_.learn_gimbal_node_id) {
      state_.gimbal_node_id = t.source_node;
    }
    if (t.source_node != state_.gimbal_node_id) {
      return;
    }
    quaternion_xyzw_to_joints(s.camera_orientation_in_body_frame_xyzw.data(), state_.roll_rad,
                              state_.pitch_rad, state_.yaw_rad);
    state_.status_received = true;
    state_.last_status_ns = now_ns;
  } else if (t.data_type_id == NodeStatus::kId) {
    if (state_.gimbal_node_id == 0 || t.source_node != state_.gimbal_node_id) {
      return;  // not (yet known to be) the gimbal
    }
    NodeStatus ns;
    if (!ns.deserialize(t.payload.data(), t.length)) {
      return;
    }
    state_.health = ns.health;
    state_.node_mode = ns.mode;
    state_.last_node_status_ns = now_ns;
    heard_node_ = true;
  }
}

std::size_t GimbalLink::produce(int64_t now_ns, can_frame* out) {
  if (start_ns_ < 0) {
    start_ns_ = now_ns;
  }
  std::size_t n = 0;
  uint8_t payload[32];
  if (now_ns >= next_node_status_ns_) {
    NodeStatus ns;
    ns.uptime_sec = static_cast<uint32_t>((now_ns - start_ns_) / kNsPerSecond);
    ns.health = NodeStatus::kHealthOk;
    ns.mode = NodeStatus::kModeOperational;
    const std::size_t len = ns.serialize(payload);
    const auto frames = encode_transfer(config_.priority, NodeStatus::kId, config_.node_id,
                                        status_tid_++, NodeStatus::kSignature, payload, len);
    for (std::size_t i = 0; i < frames.count; ++i) {
      out[n++] = frames.frames[i];
    }
    next_node_status_ns_ = now_ns + kNsPerSecond;
  }
  const bool fresh =
      has_command_ && now_ns - command_.t_ns <= seconds_to_ns(config_.command_max_age_s);
  if (fresh && now_ns >= next_command_ns_) {
    AngularCommand cmd;
    cmd.gimbal_id = config_.gimbal_id;
    cmd.mode = AngularCommand::kModeOrientationBodyFrame;
    joints_to_quaternion_xyzw(command_.roll_rad, command_.pitch_rad, command_.yaw_rad,
                              cmd.quaternion_xyzw.data());
    const std::size_t len = cmd.serialize(payload);
    const auto frames = encode_transfer(config_.priority, AngularCommand::kId, config_.node_id,
                                        command_tid_++, AngularCommand::kSignature, payload, len);
    for (std::size_t i = 0; i < frames.count; ++i) {
      out[n++] = frames.frames[i];
    }
    ++state_.commands_sent;
    next_command_ns_ = now_ns + static_cast<int64_t>(1e9 / config_.command_rate_hz);
  }
  return n;
}

int64_t GimbalLink::next_due_ns() const {
  // A command is due only while it will still be fresh: once it has gone stale (the loop
  // stopped commanding) nothing is sent, and a past due time would have the I/O thread spin.
  const bool will_send =
      has_command_ && next_command_ns_ <= command_.t_ns + seconds_to_ns(config_.command_max_age_s);
  return will_send ? std::min(next_node_status_ns_, next_command_ns_) : next_node_status_ns_;
}

GimbalState GimbalLink::state(int64_t now_ns) const {
  GimbalState s = state_;
  s.t_ns = now_ns;
  s.online = heard_node_ &&
             now_ns - state_.last_node_status_ns <= seconds_to_ns(config_.offline_timeout_s);
  s.status_fresh = state_.status_received &&
                   now_ns - state_.last_status_ns <= seconds_to_ns(config_.status_timeout_s);
  s.receiver = receiver_.stats();
  return s;
}

}  // namespace homeward::drivers
