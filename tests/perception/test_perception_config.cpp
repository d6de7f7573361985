// config/perception.yaml is the perception's settings as shipped: it holds every key the
// process reads, with the code's defaults (so reading the file and not reading it fly the
// same), and a misspelt key is refused with its path.

#include <gtest/gtest.h>

#include <fstream>

#include "homeward/common/config.hpp"
#include "homeward/perception/perception_core.hpp"

namespace homeward::perception {
namespace {

TEST(PerceptionConfig, TheShippedFileHoldsEveryKeyWithTheCodesDefaults) {
  const ConfigNode file = ConfigNode::load_file(HOMEWARD_SOURCE_DIR "/config/perception.yaml");
  PerceptionConfig from_file;
  from_file.read(file);
  from_file.validate(file);
  file.reject_unknown_keys();
  // map_dir's default depends on the user running the process; the file says so instead.
  EXPECT_EQ(file.absent_keys(), std::set<std::string>{"map_dir"});

  const ConfigNode none = ConfigNode::parse("", "defaults");
  PerceptionConfig defaults;
  defaults.read(none);
  auto shipped = file.effective();
  auto code = none.effective();
  shipped.erase("map_dir");
  code.erase("map_dir");
  EXPECT_GT(code.size(), 40u);
  for (const auto& [key, value] : code) {
    ASSERT_TRUE(shipped.count(key)) << key;
    EXPECT_EQ(shipped.at(key), value) << key << ": config/perception.yaml differs from the code";
  }
  EXPECT_EQ(shipped.size(), code.size());
}

TEST(PerceptionConfig, TheJetsonExampleLoads) {
  const auto c =
      load_config<PerceptionConfig>(HOMEWARD_SOURCE_DIR "/deploy/jetson/perception.yaml");
  EXPECT_EQ(c.map_dir, "/var/lib/homeward/map");
  EXPECT_EQ(c.flight_log_dir, "/var/log/homeward");
}

TEST(PerceptionConfig, AMisspeltOrInvalidKeyIsRefusedWithItsPath) {
  const std::string empty = ::testing::TempDir() + "homeward-empty-perception.yaml";
  std::ofstream{empty};
  try {
    load_config<PerceptionConfig>(empty);  // an empty file: every default
  } catch (const ConfigError& e) {
    FAIL() << e.what();
  }
  const ConfigNode typo = ConfigNode::parse("vo: {motion: {max_depth: 100}}\n", "p.yaml");
  PerceptionConfig c;
  c.read(typo);
  try {
    typo.reject_unknown_keys();
    FAIL() << "a misspelt key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "vo.motion.max_depth");
  }
  const ConfigNode bad = ConfigNode::parse("vo: {motion: {ratio: 1.5}}\n", "p.yaml");
  c.read(bad);
  try {
    c.validate(bad);
    FAIL() << "an invalid ratio was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "vo.motion.ratio");
  }
}

}  // namespace
}  // namespace homeward::perception
