#pragma once
// One log for every homeward process: spdlog's default logger on stderr (for the operator and
// the service manager's journal), named for the process, with the same line format and levels
// everywhere:
//   [2026-12-17 20:10:00.123] [homeward-perception] [info] map: /var/lib/homeward/map
// Levels: trace, debug, info (the default), warn, error, critical, off (--log-level).

#include <string>
#include <vector>

namespace homeward {

/// The level names --log-level accepts, for CLI11's IsMember check.
const std::vector<std::string>& log_level_names();

/// Makes the process's logger; throws std::invalid_argument on a level not in log_level_names().
void init_logging(const std::string& process_name, const std::string& level = "info");

}  // namespace homeward
