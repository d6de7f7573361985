// Configuration errors must tell the operator which file, which key and what is wrong, and a
// misspelt key must never silently fall back to its default.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "homeward/common/cli_checks.hpp"
#include "homeward/common/config.hpp"

namespace homeward {
namespace {

struct GainsConfig {
  double tau_z = 1.0;
  double zeta_z = 0.7;
  void read(const ConfigNode& n) {
    n.read("tau_z", tau_z);
    n.read("zeta_z", zeta_z);
  }
  void validate(const ConfigNode& n) const {
    n.require(tau_z > 0.0, "tau_z", "must be > 0 s");
    n.require(zeta_z > 0.0 && zeta_z <= 2.0, "zeta_z", "must be in (0, 2]");
  }
};

struct ControllerConfig {
  double rate_hz = 50.0;
  int priority = 80;
  bool lock_memory = true;
  std::string device = "/dev/ttyUSB0";
  std::array<double, 3> offset{0.0, 0.0, 0.0};
  std::vector<std::vector<double>> waypoints;
  GainsConfig gains;
  void read(const ConfigNode& n) {
    n.read("rate_hz", rate_hz);
    n.read("priority", priority);
    n.read("lock_memory", lock_memory);
    n.read("device", device);
    n.read("offset", offset);
    n.read("waypoints", waypoints);
    gains.read(n.section("gains"));
  }
  void validate(const ConfigNode& n) const {
    n.require(rate_hz >= 1.0 && rate_hz <= 1000.0, "rate_hz", "must be in [1, 1000] Hz");
    gains.validate(n.section("gains"));
  }
};

ControllerConfig load_text(const std::string& text) {
  const ConfigNode node = ConfigNode::parse(text, "control.yaml");
  ControllerConfig c;
  c.read(node);
  c.validate(node);
  node.reject_unknown_keys();
  return c;
}

TEST(Config, AbsentKeysKeepTheirDefaults) {
  const ControllerConfig c = load_text("rate_hz: 100\n");
  EXPECT_EQ(c.rate_hz, 100.0);
  EXPECT_EQ(c.priority, 80);
  EXPECT_EQ(c.device, "/dev/ttyUSB0");
  EXPECT_EQ(c.gains.tau_z, 1.0);
}

TEST(Config, EmptyDocumentIsAllDefaults) {
  const ControllerConfig c = load_text("");
  EXPECT_EQ(c.rate_hz, 50.0);
}

TEST(Config, ReadsEveryType) {
  const ControllerConfig c = load_text(
      "rate_hz: 200\npriority: 90\nlock_memory: false\ndevice: /dev/pts/3\n"
      "offset: [1, 2.5, -3]\nwaypoints: [[0, 0], [150, 0]]\ngains: {tau_z: 0.5, zeta_z: 1.0}\n");
  EXPECT_EQ(c.priority, 90);
  EXPECT_FALSE(c.lock_memory);
  EXPECT_EQ(c.device, "/dev/pts/3");
  EXPECT_EQ(c.offset[1], 2.5);
  ASSERT_EQ(c.waypoints.size(), 2u);
  EXPECT_EQ(c.waypoints[1][0], 150.0);
  EXPECT_EQ(c.gains.tau_z, 0.5);
}

TEST(Config, WrongTypeNamesFileKeyAndLine) {
  try {
    load_text("rate_hz: 50\ngains:\n  tau_z: fast\n");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), "control.yaml");
    EXPECT_EQ(e.key(), "gains.tau_z");
    EXPECT_NE(e.problem().find("expected a number"), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("'fast'"), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("line 3"), std::string::npos) << e.what();
  }
}

TEST(Config, ValidationFailureNamesTheKey) {
  try {
    load_text("gains: {zeta_z: 3}\n");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "gains.zeta_z");
    EXPECT_NE(std::string(e.what()).find("must be in (0, 2]"), std::string::npos) << e.what();
  }
}

TEST(Config, MisspeltKeyIsRejected) {
  try {
    load_text("rate_hz: 50\ngains:\n  tau_zz: 2\n");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "gains.tau_zz");
    EXPECT_NE(e.problem().find("unknown key"), std::string::npos) << e.what();
  }
}

TEST(Config, ArrayOfWrongLengthIsRejected) {
  EXPECT_THROW(load_text("offset: [1, 2]\n"), ConfigError);
}

TEST(Config, SyntaxErrorGivesLineAndColumn) {
  try {
    load_text("rate_hz: [50\n");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("not valid YAML at line"), std::string::npos) << e.what();
  }
}

TEST(Config, MissingFileIsReportedWithItsPath) {
  try {
    load_config<ControllerConfig>("/nonexistent/homeward/control.yaml");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), "/nonexistent/homeward/control.yaml");
    EXPECT_NE(e.problem().find("cannot open"), std::string::npos);
  }
}

// A key given twice kept the first value and never validated the second; a directory given as
// the file read as an empty one, every default silently used.
TEST(Config, AKeyGivenTwiceOrADirectoryIsRefused) {
  try {
    ConfigNode::parse("rt:\n  rate_hz: 50\n  rate_hz: 5000\n", "twice.yaml");
    FAIL() << "a duplicated key was taken";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "rt.rate_hz");
    EXPECT_NE(e.problem().find("lines 2 and 3"), std::string::npos) << e.problem();
  }
  EXPECT_NO_THROW(ConfigNode::parse("a: {x: 1}\nb: {x: 2}\n", "fine.yaml"));
  try {
    ConfigNode::load_file(::testing::TempDir());
    FAIL() << "a directory was read as a configuration";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.problem().find("not a regular file"), std::string::npos) << e.problem();
  }
}

TEST(Config, LoadsASectionOfAFile) {
  const std::string path = ::testing::TempDir() + "homeward_config_test.yaml";
  {
    std::ofstream out(path);
    out << "controller:\n  rate_hz: 250\n  gains: {tau_z: 2.0}\nother: {ignored: 1}\n";
  }
  const auto c = load_config<ControllerConfig>(path, "controller");
  EXPECT_EQ(c.rate_hz, 250.0);
  EXPECT_EQ(c.gains.tau_z, 2.0);
  std::remove(path.c_str());
}

}  // namespace
// Command-line numbers: CLI11's own Range let NaN through ("--speed nan" played a dataset
// unpaced); finite_range refuses it, and text that is not all a number.
TEST(CommandLine, ANumberOptionRefusesNanInfinityAndTrailingText) {
  for (const char* bad : {"nan", "inf", "-inf", "2x", "", "0.0009", "1001"}) {
    CLI::App app;
    double speed = 1.0;
    app.add_option("--speed", speed)->check(finite_range(0.001, 1000.0));
    const char* argv[] = {"tool", "--speed", bad};
    EXPECT_THROW(app.parse(3, const_cast<char**>(argv)), CLI::ValidationError) << bad;
  }
  CLI::App app;
  double speed = 1.0;
  app.add_option("--speed", speed)->check(finite_range(0.001, 1000.0));
  const char* argv[] = {"tool", "--speed", "0.5"};
  EXPECT_NO_THROW(app.parse(3, const_cast<char**>(argv)));
  EXPECT_EQ(speed, 0.5);
}

}  // namespace homeward
