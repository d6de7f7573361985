// Every process's log is set up the one way: a level the operator mistyped is refused with a
// clear error rather than silently logging everything or nothing.

#include <gtest/gtest.h>

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "homeward/common/logging.hpp"

namespace homeward {
namespace {

TEST(Logging, TheLevelGivenIsTheLevelLogged) {
  init_logging("homeward-test", "warn");
  EXPECT_EQ(spdlog::default_logger()->name(), "homeward-test");
  EXPECT_FALSE(spdlog::default_logger()->should_log(spdlog::level::info));
  EXPECT_TRUE(spdlog::default_logger()->should_log(spdlog::level::warn));
  init_logging("homeward-test", "debug");  // again in one process: the same logger, new level
  EXPECT_TRUE(spdlog::default_logger()->should_log(spdlog::level::debug));
}

TEST(Logging, AnUnknownLevelIsAnError) {
  EXPECT_THROW(init_logging("homeward-test", "loud"), std::invalid_argument);
  for (const auto& name : log_level_names()) {
    EXPECT_NO_THROW(init_logging("homeward-test", name)) << name;
  }
}

}  // namespace
}  // namespace homeward
