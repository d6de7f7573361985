#include "homeward/perception/return_checkpoint.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace homeward::perception {

namespace fs = std::filesystem;

namespace {

std::string checkpoint_path(const std::string& map_dir) { return map_dir + "/return-checkpoint"; }

}  // namespace

bool write_return_checkpoint(const std::string& map_dir, uint64_t trunk) {
  const std::string path = checkpoint_path(map_dir);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << "trunk " << trunk << "\n";
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return false;
    }
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

std::optional<uint64_t> read_return_checkpoint(const std::string& map_dir) {
  const std::string path = checkpoint_path(map_dir);
  std::error_code ec;
  const auto checkpoint_time = fs::last_write_time(path, ec);
  if (ec) {
    return std::nullopt;
  }
  for (const auto& entry : fs::directory_iterator(map_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("graph-", 0) == 0 && entry.last_write_time(ec) > checkpoint_time) {
      return std::nullopt;  // the map was written after it: an earlier mission's
    }
  }
  std::ifstream in(path);
  std::string word;
  uint64_t trunk = 0;
  if (!(in >> word >> trunk) || word != "trunk") {
    return std::nullopt;
  }
  return trunk;
}

}  // namespace homeward::perception
