#pragma once
// A MAVLink 2 signing key kept in a file: 64 hexadecimal digits, readable by its owner only
// (chmod 600), as the companion's ground link and the operator's ground station both read it.

#include <string>

#include "homeward/drivers/mavlink/frame.hpp"

namespace homeward::drivers::mavlink {

/// Throws std::runtime_error naming the file when it is missing, malformed, or readable by
/// anyone but its owner.
SecretKey read_signing_key_file(const std::string& path);

}  // namespace homeward::drivers::mavlink
