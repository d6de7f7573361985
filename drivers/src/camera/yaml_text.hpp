#pragma once
// Calibration files come as YAML written by two families of tools: OpenCV's FileStorage, which
// starts its files with a "%YAML:1.0" directive and will not read YAML without one, and
// everything else (ETH's EuRoC sensor.yaml, hand-written files), which has none and which
// yaml-cpp refuses with the directive (it is not YAML 1.2's). One reader gives each parser the
// text it wants. Private to the camera library.

#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace homeward::drivers::yaml_text {

inline std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The file for yaml-cpp: OpenCV's directive line, if any, emptied (lines keep their numbers).
inline std::string for_yaml_cpp(const std::string& path) {
  std::string text = read(path);
  if (text.rfind("%YAML:", 0) == 0) {
    text.replace(0, text.find('\n'), "");
  }
  return text;
}

/// The file for cv::FileStorage (MEMORY mode): the directive added where a YAML file lacks it.
/// XML is returned as it is.
inline std::string for_opencv(const std::string& path, bool xml) {
  std::string text = read(path);
  if (!xml && text.rfind("%YAML", 0) != 0) {
    text = "%YAML:1.0\n" + text;
  }
  return text;
}

}  // namespace homeward::drivers::yaml_text
