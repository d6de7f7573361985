#include "homeward/perception/return_checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "homeward/perception/map_store.hpp"

namespace homeward::perception {

namespace fs = std::filesystem;

namespace {

std::string checkpoint_path(const std::string& map_dir) { return map_dir + "/return-checkpoint"; }

}  // namespace

bool write_return_checkpoint(const std::string& map_dir, uint64_t trunk) {
  const std::string path = checkpoint_path(map_dir);
  const std::string tmp = path + ".tmp";
  // Written, flushed to disk, renamed over the old one, and the rename made durable: a crash
  // leaves the old checkpoint or the new one, never an empty file.
  const std::string text = "trunk " + std::to_string(trunk) + "\n";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return false;
  }
  const bool written = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                       ::fdatasync(fd) == 0;
  ::close(fd);
  if (!written || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::error_code ec;
    fs::remove(tmp, ec);
    return false;
  }
  return fsync_directory(map_dir);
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
