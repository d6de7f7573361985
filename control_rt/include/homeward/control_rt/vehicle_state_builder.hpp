#pragma once
// The VehicleState control publishes for perception: the autopilot's telemetry, the gimbal's
// joints and the camera mount they give, and the mission state. Shared by homeward-control and
// the bench's lockstep mode, so perception sees the same message from both.

#include <cstdint>

#include "homeward/common/camera_mount.hpp"
#include "homeward/drivers/autopilot/autopilot_types.hpp"
#include "homeward/drivers/gimbal/gimbal_link.hpp"
#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/vehicle_state.hpp"

namespace homeward::control {

ipc::VehicleState make_vehicle_state(const ipc::ControlStatus& status,
                                     const drivers::AutopilotTelemetry& autopilot,
                                     const drivers::GimbalState& gimbal, const CameraMount& mount,
                                     int64_t now_ns);

}  // namespace homeward::control
