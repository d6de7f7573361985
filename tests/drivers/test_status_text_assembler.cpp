// PX4's long STATUSTEXT as the bench and the ground station read it: what the operator would
// see go wrong is a refusal cut in two ("...failures firs", "t") or a line with PX4's trailing
// tab. The pieces' rules are MAVLink's (common.xml STATUSTEXT id and chunk_seq); the ground
// station's own tests (test_ground_station_text.cpp) cover gaps and interleaved lines.

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "homeward/drivers/mavlink/status_text_assembler.hpp"

namespace homeward::drivers::mavlink {
namespace {

StatusText chunk(uint16_t id, uint8_t seq, const std::string& text) {
  StatusText t;
  t.id = id;
  t.chunk_seq = seq;
  std::memcpy(t.text, text.data(), std::min(text.size(), sizeof(t.text)));
  return t;
}

TEST(StatusTextAssembler, Px4sSplitRefusalIsOneLine) {
  // PX4 v1.15.4 SITL, measured on the bench's GCS link: 50 characters, then the rest.
  const std::string first = "Arming denied: Resolve system health failures firs";
  ASSERT_EQ(first.size(), 50u);
  StatusTextAssembler texts;
  std::string line;
  EXPECT_FALSE(texts.push(chunk(3, 0, first), line));
  ASSERT_TRUE(texts.push(chunk(3, 1, "t\t"), line));
  EXPECT_EQ(line, first + "t");
}

TEST(StatusTextAssembler, OneChunkLineLosesOnlyItsTrailingWhiteSpace) {
  StatusTextAssembler texts;
  std::string line;
  ASSERT_TRUE(texts.push(chunk(0, 0, "Executing Mission\t"), line));
  EXPECT_EQ(line, "Executing Mission");
  ASSERT_TRUE(texts.push(chunk(0, 0, "  Takeoff detected"), line));
  EXPECT_EQ(line, "  Takeoff detected");
}

TEST(StatusTextAssembler, ALostFirstChunkLosesTheLine) {
  StatusTextAssembler texts;
  std::string line;
  EXPECT_FALSE(texts.push(chunk(4, 1, "t"), line)) << "the rest of a line whose start was lost";
  ASSERT_TRUE(texts.push(chunk(0, 0, "next"), line));
  EXPECT_EQ(line, "next");
}

}  // namespace
}  // namespace homeward::drivers::mavlink
