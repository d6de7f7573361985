#include "homeward/common/logging.hpp"

#include <stdexcept>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace homeward {

const std::vector<std::string>& log_level_names() {
  static const std::vector<std::string> names = {"trace", "debug",    "info", "warn",
                                                 "error", "critical", "off"};
  return names;
}

void init_logging(const std::string& process_name, const std::string& level) {
  const auto& names = log_level_names();
  bool known = false;
  for (const auto& n : names) {
    known = known || n == level;
  }
  if (!known) {
    throw std::invalid_argument("unknown log level '" + level +
                                "' (trace, debug, info, warn, error, critical, off)");
  }
  auto logger = spdlog::get(process_name);
  if (!logger) {
    logger = spdlog::stderr_color_mt(process_name);
  }
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(logger);
}

}  // namespace homeward
