#pragma once
// PX4 parameters as QGroundControl saves and loads them (config/px4/homeward.params): one
// parameter a line, "vehicle-id component-id NAME value type" separated by tabs or spaces,
// '#' starting a comment line. The bench sets the same parameters in PX4 SITL that a user
// loads on the vehicle.

#include <string>
#include <utility>
#include <vector>

namespace homeward::hil {

struct Px4Parameter {
  std::string name;
  double value = 0.0;
};

/// The parameters of a QGroundControl parameter file, in its order. Throws std::runtime_error
/// naming the file and the line of a malformed one, or the file that cannot be read.
std::vector<Px4Parameter> read_px4_parameter_file(const std::string& path);

/// config/px4/homeward.params of the source tree (or an installed share/ folder).
std::string px4_homeward_params_path();

/// `base` with each of `overrides` set: replaced where it names the same parameter, appended
/// otherwise.
std::vector<Px4Parameter> with_overrides(std::vector<Px4Parameter> base,
                                         const std::vector<Px4Parameter>& overrides);

}  // namespace homeward::hil
