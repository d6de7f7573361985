#include "homeward/drivers/mavlink/signing_key_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <stdexcept>

namespace homeward::drivers::mavlink {

namespace {

std::string octal_mode(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof(text), "%03o", static_cast<unsigned>(mode & 0777));
  return text;
}

}  // namespace

// The key file is checked as what it is before it is read: a regular file (a FIFO would block
// the reader for good, a device such as /dev/zero is no key, and "chmod 600 it" would chmod the
// device), opened non-blocking and checked again on the descriptor, readable by its owner only,
// and read to a bound.
SecretKey read_signing_key_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    throw std::runtime_error(path + ": the ground link's key file cannot be read");
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(path +
                             ": not a regular file (the key file must be a file holding 64 "
                             "hexadecimal digits)");
  }
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    ::close(fd);
    throw std::runtime_error(path + ": the key file is readable by others (mode " +
                             octal_mode(st.st_mode) + "); chmod 600 it before the link will start");
  }
  char buf[256];
  const ssize_t n = ::read(fd, buf, sizeof(buf) - 1);
  ::close(fd);
  std::string text(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  const auto first = text.find_first_not_of(" \t\r\n");
  const auto last = text.find_last_not_of(" \t\r\n");
  const std::string hex = first == std::string::npos ? "" : text.substr(first, last - first + 1);
  SecretKey key{};
  if (!parse_signing_key(hex, key)) {
    throw std::runtime_error(path + ": not a signing key (64 hexadecimal digits expected)");
  }
  return key;
}

}  // namespace homeward::drivers::mavlink
