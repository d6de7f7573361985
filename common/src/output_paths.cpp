#include "homeward/common/output_paths.hpp"

#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace homeward {
namespace fs = std::filesystem;

namespace {

// Below this a run's output cannot be whole (a report's figures alone are a few MiB); what a
// run will need is not known in advance, so this is the one case that can be refused at once.
constexpr unsigned long long kMinFreeBytes = 1ull << 20;

[[noreturn]] void refuse(const std::string& option, const std::string& path,
                         const std::string& why) {
  throw std::runtime_error(option + " " + path + ": " + why);
}

// The nearest directory that exists at or above dir (the one a new directory is made in).
fs::path existing_ancestor(fs::path dir) {
  std::error_code ec;
  while (!dir.empty() && !fs::exists(dir, ec)) {
    dir = dir.parent_path();
  }
  return dir.empty() ? fs::path(".") : dir;
}

void check_writable_directory(const fs::path& dir, const std::string& option,
                              const std::string& path) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    refuse(option, path, dir.string() + " is not a directory");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    refuse(option, path, dir.string() + " is not writable (" + std::strerror(errno) + ")");
  }
  struct statvfs disk {};
  if (::statvfs(dir.c_str(), &disk) == 0) {
    const unsigned long long free_bytes =
        static_cast<unsigned long long>(disk.f_bavail) * disk.f_frsize;
    if (free_bytes < kMinFreeBytes) {
      refuse(option, path,
             "the disk holding " + dir.string() + " is full (" + std::to_string(free_bytes) +
                 " bytes free)");
    }
  }
}

const char* kind_of(const fs::path& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  switch (st.type()) {
    case fs::file_type::directory:
      return "a directory";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::character:
    case fs::file_type::block:
      return "a device";
    case fs::file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

}  // namespace

void check_output_file(const std::string& path, const std::string& option, bool force) {
  if (path.empty()) {
    refuse(option, "''", "an output file must be named");
  }
  std::error_code ec;
  const fs::path p(path);
  if (fs::exists(p, ec)) {
    if (!fs::is_regular_file(p, ec)) {
      refuse(option, path, std::string("is ") + kind_of(p) + "; a file to write is expected");
    }
    if (!force) {
      refuse(option, path,
             "exists (an earlier run's?); give --force to replace it, or another name");
    }
  }
  check_writable_directory(p.has_parent_path() ? p.parent_path() : fs::path("."), option, path);
}

void check_output_directory(const std::string& path, const std::string& option, bool force) {
  if (path.empty()) {
    refuse(option, "''", "an output directory must be named");
  }
  std::error_code ec;
  const fs::path p(path);
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) {
      refuse(option, path, std::string("is ") + kind_of(p) + "; a directory is expected");
    }
    if (!force && !fs::is_empty(p, ec)) {
      refuse(option, path,
             "the directory holds files (an earlier run's?); give --force to replace only this "
             "tool's own files in it, or name a new or empty directory");
    }
    check_writable_directory(p, option, path);
    return;
  }
  check_writable_directory(existing_ancestor(p.parent_path()), option, path);
}

}  // namespace homeward
