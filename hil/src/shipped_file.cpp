#include "homeward/hil/shipped_file.hpp"

#include <filesystem>

#include "homeward/hil/child_process.hpp"

namespace homeward::hil {

std::string shipped_file(const std::string& relative) {
  namespace fs = std::filesystem;
  const std::string installed = executable_dir() + "/../share/homeward/" + relative;
  if (fs::exists(installed)) {
    return fs::weakly_canonical(installed).string();
  }
  return std::string(HOMEWARD_SOURCE_DIR) + "/" + relative;
}

}  // namespace homeward::hil
