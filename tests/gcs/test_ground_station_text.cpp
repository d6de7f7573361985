// The station's STATUSTEXT: what the operator would see go wrong is a long line (the firmware's
// parameters, a refusal naming one) cut into pieces, or a line stitched from the pieces of two.
// The chunks are MAVLink's (common.xml STATUSTEXT: a non-zero id, chunk_seq from 0, the chunk
// whose text holds a NUL is the last).

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/ground_protocol.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/gcs/ground_station.hpp"

namespace homeward::gcs {
namespace {

namespace mav = drivers::mavlink;

mav::SecretKey test_key() {
  mav::SecretKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i] = static_cast<uint8_t>(7 * i + 3);
  }
  return k;
}

// The companion's side: signed frames from its ids (system 1, component 191).
struct Companion {
  Companion() { encoder.enable_signing(test_key(), mav::ground::kCompanionLinkId); }
  void chunk(GroundStation& gs, uint16_t id, uint8_t seq, const std::string& text) {
    mav::StatusText t;
    t.severity = 6;
    t.id = id;
    t.chunk_seq = seq;
    std::memcpy(t.text, text.data(), std::min(text.size(), sizeof(t.text)));
    uint8_t buf[mav::kMaxFrameLength];
    const std::size_t n = encoder.encode(t, buf);
    gs.on_bytes(buf, n, 0);
  }
  mav::Encoder encoder{1, 191};
};

const std::string kFifty = "WPNAV_SPEED_UP=400 WPNAV_SPEED_DN=300 WPNAV_ACCEL_";

TEST(GroundStationText, ChunksOfOneIdArePutBackTogetherAsOneLine) {
  ASSERT_EQ(kFifty.size(), 50u);
  GroundStation gs(test_key());
  Companion c;
  c.chunk(gs, 9, 0, kFifty);
  EXPECT_TRUE(gs.vehicle().texts.empty()) << "a full chunk is not the end of the line";
  c.chunk(gs, 9, 1, "Z=200");
  ASSERT_EQ(gs.vehicle().texts.size(), 1u);
  EXPECT_EQ(gs.vehicle().texts.back(), kFifty + "Z=200");
  // A line of exactly 50 characters ends with an empty chunk.
  c.chunk(gs, 10, 0, kFifty);
  c.chunk(gs, 10, 1, "");
  EXPECT_EQ(gs.vehicle().texts.back(), kFifty);
  // id 0: the only chunk, shown at once even when it fills the field.
  c.chunk(gs, 0, 0, kFifty);
  EXPECT_EQ(gs.vehicle().texts.back(), kFifty);
  EXPECT_EQ(gs.vehicle().texts_total, 3u);
}

TEST(GroundStationText, ALostChunkLosesItsLineAndNeverJoinsTwo) {
  GroundStation gs(test_key());
  Companion c;
  c.chunk(gs, 4, 0, kFifty);
  c.chunk(gs, 4, 2, "tail of line 4");  // chunk 1 lost on the radio
  EXPECT_TRUE(gs.vehicle().texts.empty());
  c.chunk(gs, 5, 0, kFifty);  // the next line, whole
  c.chunk(gs, 5, 1, "end");
  ASSERT_EQ(gs.vehicle().texts.size(), 1u);
  EXPECT_EQ(gs.vehicle().texts.back(), kFifty + "end");
  c.chunk(gs, 6, 0, kFifty);
  c.chunk(gs, 7, 1, "another line's second chunk");
  c.chunk(gs, 0, 0, "telemetry restored");
  ASSERT_EQ(gs.vehicle().texts.size(), 2u);
  EXPECT_EQ(gs.vehicle().texts.back(), "telemetry restored");
}

}  // namespace
}  // namespace homeward::gcs
