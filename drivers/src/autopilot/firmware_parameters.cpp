#include "homeward/drivers/autopilot/firmware_parameters.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace homeward::drivers {

namespace {

constexpr const char* kArduPilotNames[] = {"WPNAV_SPEED_UP", "WPNAV_SPEED_DN", "WPNAV_ACCEL_Z",
                                           "GUID_TIMEOUT",   "GUID_OPTIONS",   "ANGLE_MAX",
                                           "FS_EKF_ACTION",  "FS_EKF_THRESH"};
constexpr const char* kPx4Names[] = {"COM_OF_LOSS_T", "COM_OBL_RC_ACT",   "COM_POSCTL_NAVL",
                                     "MPC_THR_HOVER", "MPC_Z_VEL_MAX_UP", "MPC_Z_VEL_MAX_DN"};
constexpr uint8_t kParamTypeInt32 = 6;  // MAV_PARAM_TYPE_INT32
constexpr uint8_t kParamTypeUint8 = 1, kParamTypeInt16 = 4, kParamTypeUint32 = 5;

// param_id is 16 characters, NUL-terminated only when shorter.
bool same_id(const char (&id)[16], const char* name) {
  return std::strncmp(id, name, sizeof(id)) == 0 && std::strlen(name) <= sizeof(id);
}

// PX4 sends an integer parameter's bits in the float (PARAM_ENCODE_BYTEWISE).
float decode(AutopilotProfile profile, const mavlink::ParamValue& v) {
  if (profile != AutopilotProfile::kPx4 || v.param_type == 9) {
    return v.param_value;
  }
  uint32_t bits = 0;
  std::memcpy(&bits, &v.param_value, sizeof(bits));
  switch (v.param_type) {
    case kParamTypeInt32:
      return static_cast<float>(static_cast<int32_t>(bits));
    case kParamTypeUint32:
      return static_cast<float>(bits);
    case kParamTypeInt16:
      return static_cast<float>(static_cast<int16_t>(bits & 0xFFFFu));
    case kParamTypeUint8:
      return static_cast<float>(bits & 0xFFu);
    default:
      return static_cast<float>(static_cast<int32_t>(bits));
  }
}

}  // namespace

FirmwareParameters::FirmwareParameters(AutopilotProfile profile, uint8_t target_system,
                                       uint8_t target_component, double retry_s, int attempts)
    : profile_(profile),
      target_system_(target_system),
      target_component_(target_component),
      retry_ns_(static_cast<int64_t>(retry_s * 1e9)),
      attempts_(attempts) {
  const auto fill = [this](const auto& names) {
    for (const char* name : names) {
      auto& e = table_.entries[table_.count++];
      std::strncpy(e.name, name, sizeof(e.name) - 1);
    }
  };
  if (profile == AutopilotProfile::kPx4) {
    fill(kPx4Names);
  } else {
    fill(kArduPilotNames);
  }
}

void FirmwareParameters::restart(int64_t now_ns) {
  for (std::size_t i = 0; i < table_.count; ++i) {
    table_.entries[i].state = ParameterState::kPending;
    tries_[i] = 0;
    sent_ns_[i] = now_ns;
  }
  table_.complete = false;
  ++table_.generation;
  started_ = true;
}

bool FirmwareParameters::on_value(const mavlink::ParamValue& v) {
  for (std::size_t i = 0; i < table_.count; ++i) {
    auto& e = table_.entries[i];
    if (!same_id(v.param_id, e.name)) {
      continue;
    }
    const float value = decode(profile_, v);
    if (!std::isfinite(value)) {
      return false;  // dropped: the request is retried
    }
    e.value = value;
    e.state = ParameterState::kReceived;
    update_complete();
    return true;
  }
  return false;
}

std::size_t FirmwareParameters::produce(int64_t now_ns, mavlink::Encoder& encoder, uint8_t* out) {
  if (!started_ || table_.complete) {
    return 0;
  }
  // First every request whose last attempt went unanswered for its retry period: missing.
  for (std::size_t i = 0; i < table_.count; ++i) {
    if (table_.entries[i].state == ParameterState::kPending && tries_[i] >= attempts_ &&
        now_ns >= sent_ns_[i] + retry_ns_) {
      table_.entries[i].state = ParameterState::kMissing;
    }
  }
  update_complete();
  if (table_.complete || now_ns < next_send_ns_) {
    return 0;
  }
  // Then one request a period: the first (re)due.
  for (std::size_t i = 0; i < table_.count; ++i) {
    if (table_.entries[i].state != ParameterState::kPending || tries_[i] >= attempts_ ||
        (tries_[i] > 0 && now_ns < sent_ns_[i] + retry_ns_)) {
      continue;
    }
    mavlink::ParamRequestRead r;
    r.target_system = target_system_;
    r.target_component = target_component_;
    std::memcpy(r.param_id, table_.entries[i].name, sizeof(r.param_id));
    ++tries_[i];
    sent_ns_[i] = now_ns;
    next_send_ns_ = now_ns + kRequestSpacingNs;
    return encoder.encode(r, out);
  }
  return 0;
}

int64_t FirmwareParameters::next_due_ns() const {
  int64_t due = std::numeric_limits<int64_t>::max();
  if (!started_ || table_.complete) {
    return due;
  }
  for (std::size_t i = 0; i < table_.count; ++i) {
    if (table_.entries[i].state == ParameterState::kPending) {
      due = std::min(due, tries_[i] == 0 ? sent_ns_[i] : sent_ns_[i] + retry_ns_);
    }
  }
  // Never in the past once produce() has run: the next request waits for its period.
  return std::max(due, next_send_ns_);
}

void FirmwareParameters::update_complete() {
  for (std::size_t i = 0; i < table_.count; ++i) {
    if (table_.entries[i].state == ParameterState::kPending) {
      return;
    }
  }
  table_.complete = true;
}

std::optional<float> FirmwareParameters::value(std::string_view name) const {
  return parameter_value(table_, name);
}

std::optional<float> parameter_value(const FirmwareParameterTable& table, std::string_view name) {
  for (std::size_t i = 0; i < table.count; ++i) {
    if (name == table.entries[i].name && table.entries[i].state == ParameterState::kReceived) {
      return table.entries[i].value;
    }
  }
  return std::nullopt;
}

}  // namespace homeward::drivers
