// The MAVLink mission protocol, upload direction (mavlink.io/en/services/mission.html): a
// mission arrives whole and in order; a lost MISSION_COUNT, request or item is recovered by the
// timeouts on each side; an item out of sequence is ignored; a mission too large, one the
// receiver refuses, and a silent peer all end in a clear MAV_MISSION_RESULT on both sides.

#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/drivers/mission/mission_protocol.hpp"

namespace homeward::drivers::mission {
namespace {

namespace mav = mavlink;

Mission route(int n) {
  Mission m;
  for (int i = 0; i < n; ++i) {
    Item& it = m.items[m.count++];
    it.command = i == 0 ? kCmdNavTakeoff : kCmdNavWaypoint;
    it.x = 502717000 + i * 1000;
    it.y = -1111760000 - i * 700;
    it.z = 12.0f + 0.5f * static_cast<float>(i);
    it.param4 = static_cast<float>(i);
  }
  return m;
}

// Two ends on a lossy wire: the ground station (255/190) uploading to a receiver (1/191).
// drop(frame) says whether the wire loses a frame.
struct Wire {
  mav::Encoder sender_encoder{255, 190};
  mav::Encoder receiver_encoder{1, 191};
  MissionSender sender{1, 191, Timing{0.5, 3}};
  MissionReceiver receiver{1, 191, Timing{0.5, 3}};
  std::function<bool(const mav::Frame&)> drop = [](const mav::Frame&) { return false; };
  std::vector<uint32_t> sent_to_receiver;  // message ids, in order

  std::vector<mav::Frame> parse(const uint8_t* data, std::size_t n) {
    mav::Parser parser;
    parser.push(data, n);
    std::vector<mav::Frame> frames;
    mav::Frame f;
    while (parser.next(f)) {
      if (!drop(f)) {
        frames.push_back(f);
      }
    }
    return frames;
  }

  // Runs both ends until the upload ends or `seconds` of simulated time pass, 10 ms a step.
  void run(int64_t& t, double seconds) {
    const int64_t end = t + static_cast<int64_t>(seconds * 1e9);
    std::vector<uint8_t> to_receiver, to_sender;
    for (; t < end &&
           (sender.active() || receiver.active() || !to_receiver.empty() || !to_sender.empty());
         t += 10 * kNsPerMs) {
      uint8_t buf[8 * mav::kMaxFrameLength];
      Outbox s_out{sender_encoder, buf, sizeof(buf)};
      for (const auto& f : parse(to_sender.data(), to_sender.size())) {
        sender.on_frame(f, t, s_out);
      }
      sender.poll(t, s_out);
      to_sender.clear();
      std::vector<uint8_t> next_to_receiver(buf, buf + s_out.used);

      uint8_t rbuf[8 * mav::kMaxFrameLength];
      Outbox r_out{receiver_encoder, rbuf, sizeof(rbuf)};
      for (const auto& f : parse(to_receiver.data(), to_receiver.size())) {
        sent_to_receiver.push_back(f.msgid);
        receiver.on_frame(f, t, r_out);
      }
      receiver.poll(t, r_out);
      to_sender.assign(rbuf, rbuf + r_out.used);
      to_receiver = std::move(next_to_receiver);
    }
  }
};

void expect_same(const Mission& a, const Mission& b) {
  ASSERT_EQ(a.count, b.count);
  for (uint16_t i = 0; i < a.count; ++i) {
    EXPECT_EQ(a.items[i].command, b.items[i].command) << i;
    EXPECT_EQ(a.items[i].x, b.items[i].x) << i;
    EXPECT_EQ(a.items[i].y, b.items[i].y) << i;
    EXPECT_FLOAT_EQ(a.items[i].z, b.items[i].z) << i;
    EXPECT_FLOAT_EQ(a.items[i].param4, b.items[i].param4) << i;
    EXPECT_EQ(a.items[i].frame, mav::kFrameGlobalRelativeAltInt);
  }
}

TEST(MissionProtocol, AMissionArrivesWholeAndInOrder) {
  Wire w;
  int64_t t = 0;
  const Mission m = route(20);
  w.sender.start(m, t);
  w.run(t, 10.0);
  EXPECT_EQ(w.sender.take_result(), std::optional<uint8_t>(kResultAccepted));
  Mission got;
  ASSERT_TRUE(w.receiver.take_mission(got));
  expect_same(m, got);
  EXPECT_FALSE(w.receiver.take_mission(got)) << "once";
  // MISSION_COUNT, then the 20 items, nothing resent on a clean wire.
  ASSERT_EQ(w.sent_to_receiver.size(), 21u);
  EXPECT_EQ(w.sent_to_receiver.front(), mav::MissionCount::kId);
  EXPECT_LT(t, 1 * kNsPerSecond) << "no timeout was needed";
}

TEST(MissionProtocol, LostFramesAreRecoveredByTheTimeouts) {
  Wire w;
  int lost_counts = 0, lost_items = 0, lost_requests = 0;
  w.drop = [&](const mav::Frame& f) {
    mav::MissionItemInt item;
    mav::MissionRequestInt req;
    if (f.msgid == mav::MissionCount::kId && lost_counts++ == 0) return true;
    if (mav::decode(f, item) && item.seq == 5 && lost_items++ == 0) return true;
    if (mav::decode(f, req) && req.seq == 9 && lost_requests++ == 0) return true;
    return false;
  };
  int64_t t = 0;
  const Mission m = route(12);
  w.sender.start(m, t);
  w.run(t, 20.0);
  EXPECT_EQ(w.sender.take_result(), std::optional<uint8_t>(kResultAccepted));
  Mission got;
  ASSERT_TRUE(w.receiver.take_mission(got));
  expect_same(m, got);
  EXPECT_EQ(lost_counts, 2) << "the count was sent again";
  EXPECT_EQ(lost_items, 2) << "item 5 was asked for again";
  EXPECT_EQ(lost_requests, 2) << "the request for 9 was repeated";
}

TEST(MissionProtocol, ALostFinalAckIsAnsweredAgain) {
  Wire w;
  int acks = 0;
  w.drop = [&](const mav::Frame& f) { return f.msgid == mav::MissionAck::kId && acks++ == 0; };
  int64_t t = 0;
  w.sender.start(route(4), t);
  w.run(t, 10.0);
  EXPECT_EQ(w.sender.take_result(), std::optional<uint8_t>(kResultAccepted));
  EXPECT_EQ(acks, 2);
  Mission got;
  EXPECT_TRUE(w.receiver.take_mission(got));
}

TEST(MissionProtocol, AnItemOutOfSequenceIsIgnored) {
  mav::Encoder gcs(255, 190), vehicle(1, 191);
  MissionReceiver rx(1, 191);
  uint8_t buf[4 * mav::kMaxFrameLength];
  Outbox out{vehicle, buf, sizeof(buf)};
  auto frame_of = [&](const auto& msg) {
    uint8_t b[mav::kMaxFrameLength];
    const std::size_t n = gcs.encode(msg, b);
    mav::Parser p;
    p.push(b, n);
    mav::Frame f;
    EXPECT_TRUE(p.next(f));
    return f;
  };
  mav::MissionCount c;
  c.count = 3;
  c.target_system = 1;
  c.target_component = 191;
  rx.on_frame(frame_of(c), 0, out);
  mav::MissionItemInt item;
  item.target_system = 1;
  item.target_component = 191;
  item.frame = mav::kFrameGlobalRelativeAltInt;
  item.seq = 2;  // not the one asked for
  rx.on_frame(frame_of(item), 1, out);
  EXPECT_TRUE(rx.active());
  EXPECT_FALSE(rx.take_result());
  item.seq = 0;
  rx.on_frame(frame_of(item), 2, out);
  item.seq = 1;
  rx.on_frame(frame_of(item), 3, out);
  item.seq = 2;
  rx.on_frame(frame_of(item), 4, out);
  EXPECT_EQ(rx.take_result(), std::optional<uint8_t>(kResultAccepted));
  Mission got;
  EXPECT_TRUE(rx.take_mission(got));
  EXPECT_EQ(got.count, 3);
}

TEST(MissionProtocol, TooManyItemsIsNoSpaceOnBothSides) {
  Wire w;
  int64_t t = 0;
  Mission m = route(3);
  m.count = kMaxItems + 1;  // what a larger sender would announce
  w.sender.start(m, t);
  w.run(t, 5.0);
  EXPECT_EQ(w.sender.take_result(), std::optional<uint8_t>(kResultNoSpace));
  EXPECT_EQ(w.receiver.take_result(), std::optional<uint8_t>(kResultNoSpace));
  Mission got;
  EXPECT_FALSE(w.receiver.take_mission(got));
}

TEST(MissionProtocol, AReceiverThatCannotFlyItRefusesIt) {
  Wire w;
  w.receiver.set_validator([](const Mission& m) {
    return m.items[m.count - 1].command == kCmdNavWaypoint ? kResultAccepted : kResultUnsupported;
  });
  int64_t t = 0;
  Mission m = route(4);
  m.items[3].command = 31000;  // not a command this receiver flies
  w.sender.start(m, t);
  w.run(t, 5.0);
  EXPECT_EQ(w.sender.take_result(), std::optional<uint8_t>(kResultUnsupported));
  Mission got;
  EXPECT_FALSE(w.receiver.take_mission(got)) << "a refused mission is not kept";
}

TEST(MissionProtocol, ASilentPeerEndsTheUploadAsCancelled) {
  Wire w;
  w.drop = [](const mav::Frame&) { return true; };  // nothing gets through
  int64_t t = 0;
  w.sender.start(route(5), t);
  w.run(t, 10.0);
  EXPECT_FALSE(w.sender.active());
  EXPECT_EQ(w.sender.take_result(), std::optional<uint8_t>(kResultCancelled));
  EXPECT_LE(t, 3 * kNsPerSecond) << "gave up after its retries (4 x 0.5 s)";

  // A sender that goes silent after the count: the receiver gives up the same way.
  Wire v;
  bool count_seen = false;
  v.drop = [&](const mav::Frame& f) {
    if (f.msgid == mav::MissionCount::kId && !count_seen) {
      count_seen = true;
      return false;
    }
    return f.msgid == mav::MissionItemInt::kId || f.msgid == mav::MissionCount::kId;
  };
  int64_t u = 0;
  v.sender.start(route(5), u);
  v.run(u, 10.0);
  EXPECT_EQ(v.receiver.take_result(), std::optional<uint8_t>(kResultCancelled));
  EXPECT_FALSE(v.receiver.active());
}

}  // namespace
}  // namespace homeward::drivers::mission
