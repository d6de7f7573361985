#include "homeward/control_rt/firmware_parameter_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "homeward/drivers/autopilot/firmware_parameters.hpp"

namespace homeward::control {

void FirmwareCheckConfig::read(const ConfigNode& n) {
  n.read("guid_timeout_max_s", guid_timeout_max_s);
}

void FirmwareCheckConfig::validate(const ConfigNode& n) const {
  n.require(guid_timeout_max_s > 0.0 && guid_timeout_max_s <= 5.0, "guid_timeout_max_s",
            "must be in (0, 5] s (GUID_TIMEOUT's range)");
}

namespace {

void list_missing(const drivers::FirmwareParameterTable& t, char* out, std::size_t size) {
  std::size_t used = 0;
  out[0] = '\0';
  for (std::size_t i = 0; i < t.count && used < size; ++i) {
    if (t.entries[i].state == drivers::ParameterState::kMissing) {
      const int n =
          std::snprintf(out + used, size - used, "%s%s", used > 0 ? ", " : "", t.entries[i].name);
      used += n > 0 ? static_cast<std::size_t>(n) : 0;
    }
  }
}

// The first value that makes the return unsafe, into problem; false when there is none.
bool unsafe_value(const drivers::FirmwareParameterTable& t, drivers::AutopilotProfile profile,
                  const FirmwareCheckConfig& config, char* problem, std::size_t size) {
  using drivers::parameter_value;
  if (profile == drivers::AutopilotProfile::kPx4) {
    if (const auto v = parameter_value(t, "COM_OF_LOSS_T"); v && *v <= 0.0f) {
      std::snprintf(problem, size, "COM_OF_LOSS_T %g: must be > 0 s (an offboard loss unseen)",
                    static_cast<double>(*v));
      return true;
    }
    return false;
  }
  if (const auto v = parameter_value(t, "GUID_OPTIONS");
      v && (static_cast<uint32_t>(*v) & 8u) != 0) {
    std::snprintf(problem, size,
                  "GUID_OPTIONS %g: bit 3 (thrust as thrust) must be clear: homeward sends a "
                  "climb rate",
                  static_cast<double>(*v));
    return true;
  }
  if (const auto v = parameter_value(t, "GUID_TIMEOUT");
      v && (*v <= 0.0f || *v > config.guid_timeout_max_s + 1e-3)) {
    std::snprintf(problem, size, "GUID_TIMEOUT %g: must be in (0, %g] s", static_cast<double>(*v),
                  config.guid_timeout_max_s);
    return true;
  }
  if (const auto v = parameter_value(t, "FS_EKF_ACTION"); v && std::lround(*v) == 3) {
    std::snprintf(problem, size,
                  "FS_EKF_ACTION 3: must be 1 or 2 (3 lands in GUIDED_NOGPS, ending the return)");
    return true;
  }
  return false;
}

}  // namespace

FirmwareCheck check_firmware_parameters(const drivers::FirmwareParameterTable& t,
                                        drivers::AutopilotProfile profile,
                                        const AuthorityConfig& authority, double max_tilt_rad,
                                        const FirmwareCheckConfig& config) {
  FirmwareCheck c;
  c.authority = authority;
  c.max_tilt_rad = max_tilt_rad;
  if (t.generation == 0 || !t.complete) {
    return c;
  }
  list_missing(t, c.missing, sizeof(c.missing));
  if (const auto v = drivers::parameter_value(t, "FS_EKF_ACTION")) {
    c.authority.fs_ekf_action = static_cast<int>(std::lround(*v));
  }
  if (const auto v = drivers::parameter_value(t, "COM_POSCTL_NAVL")) {
    c.authority.com_posctl_navl = static_cast<int>(std::lround(*v));
  }
  if (const auto v = drivers::parameter_value(t, "ANGLE_MAX"); v && *v > 0.0f) {
    c.max_tilt_rad = std::min(max_tilt_rad, static_cast<double>(*v) / 100.0 * M_PI / 180.0);
  }
  c.verdict = unsafe_value(t, profile, config, c.problem, sizeof(c.problem))
                  ? FirmwareVerdict::kUnfit
                  : FirmwareVerdict::kFit;
  return c;
}

void describe_parameters(const drivers::FirmwareParameterTable& t, char* out, std::size_t size) {
  std::size_t used = 0;
  out[0] = '\0';
  for (std::size_t i = 0; i < t.count && used < size; ++i) {
    const auto& e = t.entries[i];
    const int n =
        e.state == drivers::ParameterState::kReceived
            ? std::snprintf(out + used, size - used, "%s%s=%g", used > 0 ? " " : "", e.name,
                            static_cast<double>(e.value))
            : std::snprintf(out + used, size - used, "%s%s=?", used > 0 ? " " : "", e.name);
    used += n > 0 ? static_cast<std::size_t>(n) : 0;
  }
}

}  // namespace homeward::control
