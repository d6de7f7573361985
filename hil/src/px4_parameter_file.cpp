#include "homeward/hil/px4_parameter_file.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "homeward/hil/shipped_file.hpp"

namespace homeward::hil {

std::vector<Px4Parameter> read_px4_parameter_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error("cannot read PX4 parameter file " + path);
  }
  std::vector<Px4Parameter> parameters;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') {
      continue;
    }
    std::istringstream fields(line);
    int vehicle = 0;
    int component = 0;
    int type = 0;
    Px4Parameter p;
    std::string rest;
    // MAV_PARAM_TYPE 1-10: the integer and float types QGroundControl writes.
    if (!(fields >> vehicle >> component >> p.name >> p.value >> type) || (fields >> rest) ||
        p.name.size() > 16 || type < 1 || type > 10) {
      throw std::runtime_error(path + ":" + std::to_string(number) +
                               ": not 'vehicle-id component-id NAME value type': " + line);
    }
    parameters.push_back(p);
  }
  return parameters;
}

std::string px4_homeward_params_path() { return shipped_file("config/px4/homeward.params"); }

std::vector<Px4Parameter> with_overrides(std::vector<Px4Parameter> base,
                                         const std::vector<Px4Parameter>& overrides) {
  for (const auto& o : overrides) {
    bool replaced = false;
    for (auto& b : base) {
      if (b.name == o.name) {
        b.value = o.value;
        replaced = true;
      }
    }
    if (!replaced) {
      base.push_back(o);
    }
  }
  return base;
}

}  // namespace homeward::hil
