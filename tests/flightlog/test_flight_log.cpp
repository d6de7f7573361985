// homeward's flight logs are PX4 ULog files that an independent reader (@foxglove/ulog) opens:
// every topic, field values exact, logged lines with their levels, and dropouts where the ring
// was full. And a recorder whose producer outruns its writer drops and counts, never blocks.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "crafted_ulog.hpp"
#include "foxglove_ulog.hpp"
#include "homeward/flightlog/flight_recorder.hpp"
#include "homeward/flightlog/ulog_reader.hpp"
#include "homeward/flightlog/ulog_writer.hpp"

namespace homeward::flightlog {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

std::vector<Topic> topics() {
  return {{"vehicle_sample", "uint64_t timestamp;float roll;int32_t offset;uint8_t state;"},
          {"big_sample", "uint64_t timestamp;uint64_t sequence;double value;"}};
}

void put_sample(FlightRecorder& r, uint64_t t, float roll, int32_t offset, uint8_t state) {
  uint8_t buf[FlightRecorder::kMaxPayload];
  UlogPacker p(buf, sizeof(buf));
  p.put(t).put(roll).put(offset).put(state);
  r.record(0, buf, p.size());
}

TEST(FlightLog, AnIndependentReaderSeesEveryTopicFieldAndLine) {
  const std::string path = temp_path("homeward-test-flight.ulg");
  {
    FlightRecorder r(path, "homeward-test", topics(), 1000);
    r.start();
    put_sample(r, 2000, 0.25f, -7, 3);
    put_sample(r, 3000, -0.5f, 42, 5);
    uint8_t buf[FlightRecorder::kMaxPayload];
    UlogPacker p(buf, sizeof(buf));
    p.put(uint64_t{4000}).put(uint64_t{12345678901234ull}).put(3.141592653589793);
    r.record(1, buf, p.size());
    r.text('6', 2500, "LEARN -> RETURN: GPS lost");
    r.stop();
    EXPECT_EQ(r.dropped(), 0u);
    EXPECT_EQ(r.written(), 4u);
  }
  test::ForeignUlog f;
  std::string why;
  if (!test::read_with_foxglove(path, f, why)) {
    GTEST_SKIP() << "skipped: " << why;
  }
  ASSERT_EQ(f.dropouts, 0) << why;
  EXPECT_EQ(f.info["sys_name"], "homeward");
  EXPECT_EQ(f.info["process"], "homeward-test");
  EXPECT_EQ(f.counts["vehicle_sample"], 2u);
  EXPECT_EQ(f.counts["big_sample"], 1u);
  EXPECT_EQ(f.first["vehicle_sample"]["timestamp"], "2000");
  EXPECT_EQ(f.first["vehicle_sample"]["roll"], "0.25");
  EXPECT_EQ(f.first["vehicle_sample"]["offset"], "-7");
  EXPECT_EQ(f.last["vehicle_sample"]["state"], "5");
  EXPECT_EQ(f.last["vehicle_sample"]["roll"], "-0.5");
  EXPECT_EQ(f.first["big_sample"]["sequence"], "12345678901234");
  EXPECT_EQ(f.first["big_sample"]["value"], "3.141592653589793");
  ASSERT_EQ(f.logs.size(), 1u);
  EXPECT_EQ(f.logs[0].message, "LEARN -> RETURN: GPS lost");
  EXPECT_EQ(f.logs[0].timestamp, "2500");
}

TEST(FlightLog, AProducerThatOutrunsTheWriterDropsAndCountsNeverBlocks) {
  const std::string path = temp_path("homeward-test-flood.ulg");
  const int kRecords = 5000;
  uint64_t dropped = 0, written = 0;
  {
    FlightRecorder r(path, "homeward-test", topics(), 0);
    // The writer not yet draining (a disk that stalls): the ring fills, and every push after
    // that returns at once, dropped and counted.
    for (int i = 0; i < kRecords; ++i) {
      put_sample(r, static_cast<uint64_t>(i), 0.0f, i, 0);
    }
    EXPECT_EQ(r.dropped(), static_cast<uint64_t>(kRecords) - FlightRecorder::kRing);
    r.start();
    put_sample(r, kRecords, 0.0f, kRecords, 0);  // room again once the writer drains
    r.stop();
    dropped = r.dropped();
    written = r.written();
  }
  EXPECT_EQ(written + dropped, static_cast<uint64_t>(kRecords) + 1) << "every record accounted";
  const UlogLog ours = read_ulog(path);
  EXPECT_GE(ours.dropouts, 1u) << "the gap is marked in the file";
  test::ForeignUlog f;
  std::string why;
  if (!test::read_with_foxglove(path, f, why)) {
    GTEST_SKIP() << "skipped: " << why;
  }
  EXPECT_EQ(f.counts["vehicle_sample"], written);
  EXPECT_GE(f.dropouts, 1);
  bool told = false;
  for (const auto& l : f.logs) {
    told = told || l.message.find("records dropped") != std::string::npos;
  }
  EXPECT_TRUE(told) << "a logged line says how many were dropped";
}

TEST(FlightLog, ALogCutShortInFlightReadsUpToItsLastWholeMessage) {
  const std::string path = temp_path("homeward-test-cut.ulg");
  {
    FlightRecorder r(path, "homeward-test", topics(), 0);
    r.start();
    for (int i = 0; i < 10; ++i) {
      put_sample(r, static_cast<uint64_t>(i), 0.0f, i, 0);
    }
    r.stop();
  }
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size - 5);  // a crash mid-write
  const UlogLog log = read_ulog(path);
  EXPECT_TRUE(log.truncated);
  EXPECT_EQ(log.topics.at("vehicle_sample").rows.size(), 9u);
  EXPECT_EQ(log.topics.at("vehicle_sample").column("offset").back(), 8.0);
}

TEST(FlightLog, ANonLogFileIsRefusedWithItsPath) {
  const std::string path = temp_path("homeward-test-not-a-log.ulg");
  std::ofstream(path) << "not a log";
  try {
    read_ulog(path);
    FAIL() << "read a text file as a ULog";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

// Logs a hostile or broken writer could leave: each is refused with its path, or read as far as
// it makes sense, never a crash or an allocation without bound.
TEST(FlightLog, MalformedLogsAreRefusedOrReadAsFarAsTheyGo) {
  const std::string path = temp_path("homeward-test-malformed.ulg");
  // An array no message could hold (91 bytes declaring float[2000000000]).
  std::ofstream(path, std::ios::binary)
      << test::craft_ulog({{'F', "big:uint64_t timestamp;float[2000000000] x;"}});
  EXPECT_THROW(read_ulog(path), std::runtime_error);
  std::ofstream(path, std::ios::binary) << test::craft_ulog({{'F', "bad:float[abc] x;"}});
  EXPECT_THROW(read_ulog(path), std::runtime_error);
  // A format redefined after its subscription: rows shorter than the fields read as NaN there.
  const uint64_t t = 5;
  const float v = 2.5f;
  std::ofstream(path, std::ios::binary) << test::craft_ulog(
      {{'F', "topic:uint64_t timestamp;float a;float b;"},
       {'A', test::subscription(1, "topic")},
       {'F', "topic:uint64_t timestamp;"},
       {'D', test::data(1, std::string(reinterpret_cast<const char*>(&t), 8) +
                               std::string(reinterpret_cast<const char*>(&v), 4))}});
  const UlogLog log = read_ulog(path);
  ASSERT_EQ(log.topics.at("topic").rows.size(), 1u);
  EXPECT_TRUE(std::isnan(log.topics.at("topic").column("b").at(0)));
  // Not a file at all, or not there.
  EXPECT_THROW(read_ulog(::testing::TempDir()), std::runtime_error);
  try {
    read_ulog(path + ".missing");
    FAIL() << "read a file that is not there";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace homeward::flightlog
