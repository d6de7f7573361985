#include "homeward/hil/px4_airframe.hpp"

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "homeward/common/parse_number.hpp"

namespace homeward::hil {

Px4Params read_px4_airframe_defaults(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  Px4Params params;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    std::string param, verb, name, value;
    if (!(words >> param >> verb) || param != "param" || verb != "set-default") {
      continue;
    }
    std::optional<double> v;
    if (words >> name >> value) {
      v = parse_double(value);
    }
    if (!v || !std::isfinite(*v)) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": '" + line +
                               "' does not give a parameter a number");
    }
    params[name] = *v;
  }
  return params;
}

RotorLayout px4_rotor_layout(const Px4Params& params) {
  auto get = [&params](const std::string& name) {
    const auto it = params.find(name);
    if (it == params.end()) {
      throw std::invalid_argument(name + " is not set: the airframe does not place its rotors");
    }
    return it->second;
  };
  if (get("CA_ROTOR_COUNT") != 4.0) {
    throw std::invalid_argument("CA_ROTOR_COUNT is " + std::to_string(get("CA_ROTOR_COUNT")) +
                                ": the bench flies quadrotors only");
  }
  RotorLayout layout;
  for (int n = 0; n < 4; ++n) {
    const std::string rotor = "CA_ROTOR" + std::to_string(n);
    // FRD to FLU: y and z change sign; a CCW rotor (KM > 0) turns the body clockwise, which is
    // negative about FLU z.
    const double px = get(rotor + "_PX");
    const double py = get(rotor + "_PY");
    const double km = get(rotor + "_KM");
    layout[static_cast<std::size_t>(n)] = Rotor{Eigen::Vector2d(px, -py), -km};
  }
  return layout;
}

}  // namespace homeward::hil
