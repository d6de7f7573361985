#include "homeward/drivers/mavlink/signing_key_file.hpp"

#include <sys/stat.h>

#include <fstream>
#include <stdexcept>

namespace homeward::drivers::mavlink {

SecretKey read_signing_key_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw std::runtime_error(path + ": the ground link's key file cannot be read");
  }
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    throw std::runtime_error(path + ": the key file is readable by others (mode " +
                             std::to_string(st.st_mode & 0777) +
                             " decimal); chmod 600 it before the link will start");
  }
  std::ifstream in(path);
  std::string hex;
  in >> hex;
  SecretKey key{};
  if (!parse_signing_key(hex, key)) {
    throw std::runtime_error(path + ": not a signing key (64 hexadecimal digits expected)");
  }
  return key;
}

}  // namespace homeward::drivers::mavlink
