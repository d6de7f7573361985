// The files the project ships are found wherever the binary runs from: a build folder outside
// the source tree (homeward-mission --faults looked beside its own binary and failed there), or
// an install prefix's share/homeward.

#include <gtest/gtest.h>

#include <filesystem>

#include "homeward/hil/shipped_file.hpp"

namespace homeward::hil {
namespace {

TEST(ShippedFile, TheFaultMatrixBaseAndTheArduPilotParametersAreFound) {
  for (const char* f : {"config/scenarios/faults-base.yaml", "config/ardupilot/homeward.parm"}) {
    const std::string path = shipped_file(f);
    EXPECT_TRUE(std::filesystem::is_regular_file(path)) << f << " -> " << path;
  }
}

}  // namespace
}  // namespace homeward::hil
