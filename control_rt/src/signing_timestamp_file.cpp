#include "homeward/control_rt/signing_timestamp_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace homeward::control {

std::optional<uint64_t> read_signing_timestamp(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    if (access(path.c_str(), F_OK) != 0) {
      return std::nullopt;
    }
    throw std::runtime_error(path + ": cannot read the stored signing timestamp");
  }
  std::string text;
  std::getline(in, text);
  if (text.empty() || text.size() > 20 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    throw std::runtime_error(path + ": not a signing timestamp (expected one decimal number)");
  }
  try {
    return std::stoull(text);
  } catch (const std::out_of_range&) {
    throw std::runtime_error(path + ": the stored signing timestamp " + text +
                             " is beyond 64 bits (a corrupt file)");
  }
}

void write_signing_timestamp(const std::string& path, uint64_t timestamp) {
  const std::string tmp = path + ".tmp";
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) {
    throw std::runtime_error(tmp + ": " + std::strerror(errno));
  }
  char line[32];
  const int n =
      std::snprintf(line, sizeof(line), "%llu\n", static_cast<unsigned long long>(timestamp));
  const bool ok = write(fd, line, static_cast<std::size_t>(n)) == n && fsync(fd) == 0;
  const int saved = errno;
  close(fd);
  if (!ok || rename(tmp.c_str(), path.c_str()) != 0) {
    unlink(tmp.c_str());
    throw std::runtime_error(
        path + ": cannot store the signing timestamp: " + std::strerror(ok ? errno : saved));
  }
}

}  // namespace homeward::control
