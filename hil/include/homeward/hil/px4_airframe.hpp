#pragma once
// What PX4's airframe file says about the vehicle the bench must fly for it: the
// `param set-default NAME VALUE` lines of etc/init.d-posix/airframes/<N>_<name> (10016_none_iris
// for the SITL build in ../shared/tools/px4-sitl), and from them the rotor geometry PX4's
// control allocation assumes (CA_ROTOR_COUNT, CA_ROTORn_PX / _PY in metres, body FRD, and
// CA_ROTORn_KM, the reaction torque per newton of thrust, positive for a rotor turning
// counter-clockwise seen from above). Motor n + 1 (PWM_MAIN_FUNCn = 101 + n) drives rotor n.

#include <map>
#include <string>

#include "homeward/hil/quad_frame.hpp"

namespace homeward::hil {

using Px4Params = std::map<std::string, double>;

/// The airframe file's parameter defaults. Throws std::runtime_error naming the file and the
/// line for a file that cannot be read or a value that is not a number.
Px4Params read_px4_airframe_defaults(const std::string& path);

/// The rotors as QuadFrame takes them (FLU, torque about z up). Throws std::invalid_argument
/// naming the parameter for a frame that is not a quadrotor or lacks a rotor's position.
RotorLayout px4_rotor_layout(const Px4Params& params);

}  // namespace homeward::hil
