// The ground link: what the operator would see go wrong is a command that does not arrive or
// arrives twice, a forged or replayed command that changes the vehicle's state, a status stream
// too fat for a telemetry radio, or a key file anyone can read.

#include <gtest/gtest.h>

#include <cstring>

#include <sys/stat.h>
#include "../gcs/route_fixture.hpp"

#include <filesystem>
#include <fstream>

#include "homeward/common/clock.hpp"
#include "homeward/control_rt/control_core.hpp"
#include "homeward/control_rt/ground_link.hpp"
#include "homeward/control_rt/signing_timestamp_file.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/ground_protocol.hpp"
#include "homeward/drivers/mavlink/messages.hpp"
#include "homeward/drivers/mavlink/signing_key_file.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/gcs/ground_station.hpp"

namespace homeward::control {
namespace {

namespace mav = drivers::mavlink;
namespace ground = drivers::mavlink::ground;
namespace fs = std::filesystem;
// The operator's side, which the companion's link is tested against.
using gcs::CommandResult;
using gcs::GroundStation;
using mav::read_signing_key_file;

mav::SecretKey key_of(uint8_t seed) {
  mav::SecretKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i] = static_cast<uint8_t>(seed * 31 + i);
  }
  return k;
}

std::vector<ipc::CommandType> drain(GroundLink& link) {
  std::vector<ipc::CommandType> out;
  ipc::OperatorCommand c;
  while (link.take_command(c)) {
    out.push_back(c.type);
  }
  return out;
}

// The operator's command through the link into the real ControlCore, and control's verdict
// back as the command's COMMAND_ACK.
struct CompanionRig {
  explicit CompanionRig(const mav::SecretKey& key) : link(GroundLinkConfig{}, key), gs(key) {
    autopilot.link_ok = true;
    autopilot.gps_ok = true;
    autopilot.mode = drivers::FlightMode::kLoiter;
    autopilot.parameters.complete = true;  // read, none held: the configured values stand in
    autopilot.parameters.generation = 1;
  }
  uint8_t say(ipc::CommandType c) {
    std::vector<uint8_t> bytes;
    EXPECT_TRUE(gs.encode_command(c, bytes));
    link.on_bytes(bytes.data(), bytes.size(), t);
    std::vector<ipc::OperatorCommand> cmds;
    for (ipc::OperatorCommand oc; link.take_command(oc);) {
      cmds.push_back(oc);
    }
    EXPECT_EQ(cmds.size(), 1u);
    ControlInputs in;
    in.now_ns = t;
    in.autopilot = &autopilot;
    in.commands = cmds.data();
    in.command_count = cmds.size();
    in.operator_heard_ns = t;
    core.step(in, out);
    link.set_status(GroundStatus{out.status, ipc::Phase::kIdle, false, 0, autopilot.parameters,
                                 core.firmware()});
    std::vector<uint8_t> back;
    link.produce(t, back);
    gs.on_bytes(back.data(), back.size(), t);
    t += kNsPerSecond / 10;
    CommandResult r;
    EXPECT_TRUE(gs.take_ack(r));
    return r.result;
  }
  GroundLink link;
  GroundStation gs;
  ControlCore core{ControlConfig{}};
  ControlOutputs out;
  drivers::AutopilotTelemetry autopilot;
  int64_t t = kNsPerSecond;
};

TEST(GroundLink, EachCommandIsAcknowledgedWithControlsVerdict) {
  CompanionRig rig(key_of(1));
  using C = ipc::CommandType;
  EXPECT_EQ(rig.say(C::kHold), mav::kResultDenied) << "nothing to hold on the ground";
  EXPECT_EQ(rig.say(C::kResume), mav::kResultDenied);
  EXPECT_EQ(rig.say(C::kStartMission), mav::kResultAccepted);
  EXPECT_EQ(rig.say(C::kStartMission), mav::kResultTemporarilyRejected)
      << "the first mode switch is still unanswered";
  EXPECT_EQ(rig.say(C::kLearn), mav::kResultAccepted);
  EXPECT_EQ(rig.say(C::kLearn), mav::kResultAccepted) << "already learning: granted";
  EXPECT_EQ(rig.say(C::kTakeAuthority), mav::kResultDenied) << "the mission flies, not homeward";
  EXPECT_EQ(rig.say(C::kHold), mav::kResultAccepted);
  EXPECT_EQ(rig.say(C::kResume), mav::kResultAccepted);
  EXPECT_EQ(rig.say(C::kReleaseToPilot), mav::kResultAccepted);
  EXPECT_EQ(rig.say(C::kReturn), mav::kResultDenied) << "no map to fly home on";
  EXPECT_EQ(rig.link.stats().commands_accepted, 11u);  // taken off the link, each answered
  EXPECT_EQ(rig.link.stats().rejected, 0u);
}

TEST(GroundLink, TheGroundIsToldWhichAutopilotTelemetryIsMissingAndWhenItIsBack) {
  CompanionRig rig(key_of(4));
  rig.autopilot.telemetry_missing = 1u << 0 | 1u << 2;  // ATTITUDE, GPS_RAW_INT
  EXPECT_EQ(rig.say(ipc::CommandType::kStartMission), mav::kResultTemporarilyRejected);
  ASSERT_FALSE(rig.gs.vehicle().texts.empty());
  EXPECT_EQ(rig.gs.vehicle().texts.back(), "telemetry missing: ATTITUDE, GPS_RAW_INT");
  const std::size_t lines = rig.gs.vehicle().texts.size();
  EXPECT_EQ(rig.say(ipc::CommandType::kStartMission), mav::kResultTemporarilyRejected);
  EXPECT_EQ(rig.gs.vehicle().texts.size(), lines) << "said once, not every status";
  rig.autopilot.telemetry_missing = 0;
  EXPECT_EQ(rig.say(ipc::CommandType::kStartMission), mav::kResultAccepted);
  EXPECT_EQ(rig.gs.vehicle().texts.back(), "telemetry restored");
}

// Perception's map stopped reaching the disk in flight: control's status carries it from the
// snapshot, and the ground is told once, with how much of the map is on the disk.
TEST(GroundLink, AMapStorageFailureIsToldToTheGroundOnceWithWhatIsOnDisk) {
  CompanionRig rig(key_of(6));
  ipc::LocalizationSnapshot s;
  s.phase = ipc::Phase::kLearn;
  s.image_t_ns = rig.t;
  s.map_vertex_count = 120;
  s.map_vertices_durable = 101;
  s.map_storage_failed = 1;
  auto tell = [&] {
    ControlInputs in;
    in.now_ns = rig.t;
    in.autopilot = &rig.autopilot;
    in.snapshot = &s;
    in.snapshot_new = true;
    in.operator_heard_ns = rig.t;
    rig.core.step(in, rig.out);
    rig.link.set_status(GroundStatus{rig.out.status, s.phase, false, 0, rig.autopilot.parameters,
                                     rig.core.firmware()});
    std::vector<uint8_t> back;
    rig.link.produce(rig.t, back);
    rig.gs.on_bytes(back.data(), back.size(), rig.t);
    rig.t += kNsPerSecond / 10;
  };
  tell();
  EXPECT_EQ(rig.out.status.map_storage_failed, 1);
  EXPECT_EQ(rig.out.status.map_vertices, 120u);
  EXPECT_EQ(rig.out.status.map_vertices_durable, 101u);
  const auto& texts = rig.gs.vehicle().texts;
  ASSERT_FALSE(texts.empty());
  EXPECT_EQ(texts.back(), "map storage failed: 101/120 vertices on disk");
  const std::size_t lines = texts.size();
  s.map_vertex_count = 130;
  tell();
  tell();
  EXPECT_EQ(rig.gs.vehicle().texts.size(), lines) << "told once, not every status";
}

// The firmware's parameters are told to the ground once per reading, and a value that makes the
// return unsafe is named in the refusal the operator sees before the mission is refused.
TEST(GroundLink, TheFirmwaresParametersAndAnUnfitOneAreToldOnce) {
  CompanionRig rig(key_of(7));
  auto& t = rig.autopilot.parameters;
  const drivers::FirmwareParameterTable none;
  t = none;
  for (const auto& [name, value] :
       std::vector<std::pair<const char*, float>>{{"WPNAV_SPEED_UP", 250}, {"GUID_OPTIONS", 8}}) {
    auto& e = t.entries[t.count++];
    std::strncpy(e.name, name, sizeof(e.name) - 1);
    e.value = value;
    e.state = drivers::ParameterState::kReceived;
  }
  std::strncpy(t.entries[t.count++].name, "ANGLE_MAX", 16);
  t.entries[t.count - 1].state = drivers::ParameterState::kMissing;
  t.complete = true;
  t.generation = 3;
  EXPECT_EQ(rig.say(ipc::CommandType::kStartMission), mav::kResultDenied);
  std::string all = "|";
  for (const auto& line : rig.gs.vehicle().texts) {
    all += line + "|";
  }
  // Longer than one STATUSTEXT's 50 characters: chunked (id, chunk_seq) and put back together
  // at the station, whole.
  EXPECT_NE(all.find("|firmware: WPNAV_SPEED_UP=250 GUID_OPTIONS=8 ANGLE_MAX=?|"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("|not read (configured values used): ANGLE_MAX|"), std::string::npos) << all;
  EXPECT_NE(all.find("|start-mission refused: GUID_OPTIONS 8: bit 3 (thrust as thrust) must be "
                     "clear: homeward sends a climb rate|"),
            std::string::npos)
      << all;
  const std::size_t lines = rig.gs.vehicle().texts.size();
  rig.say(ipc::CommandType::kStartMission);
  EXPECT_EQ(rig.gs.vehicle().texts.size(), lines) << "told once per reading";
}

// A serial port where no autopilot answers: the ground station is told so in words, and learn
// is "try again" rather than "accepted" until the autopilot is heard.
TEST(GroundLink, AnAutopilotThatWasNeverHeardIsNamedAndLearnWaitsForIt) {
  CompanionRig rig(key_of(5));
  rig.autopilot.link_ok = false;
  EXPECT_EQ(rig.say(ipc::CommandType::kLearn), mav::kResultTemporarilyRejected);
  const auto& texts = rig.gs.vehicle().texts;
  ASSERT_FALSE(texts.empty());
  EXPECT_EQ(texts.front(), "autopilot not heard: check the serial link");
  rig.autopilot.link_ok = true;
  rig.autopilot.last_heartbeat_ns = rig.t;
  EXPECT_EQ(rig.say(ipc::CommandType::kLearn), mav::kResultAccepted);
  EXPECT_EQ(rig.gs.vehicle().texts.back(), "autopilot heard");
}

TEST(GroundLink, ACommandControlNeverJudgesIsAcknowledgedFailed) {
  const auto key = key_of(1);
  GroundLink link(GroundLinkConfig{}, key);
  GroundStation gs(key);
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(gs.encode_command(ipc::CommandType::kReturn, bytes));
  link.on_bytes(bytes.data(), bytes.size(), kNsPerSecond);
  EXPECT_EQ(drain(link), std::vector<ipc::CommandType>{ipc::CommandType::kReturn});
  std::vector<uint8_t> back;
  link.produce(kNsPerSecond + kNsPerSecond / 2, back);
  gs.on_bytes(back.data(), back.size(), kNsPerSecond);
  CommandResult r;
  EXPECT_FALSE(gs.take_ack(r)) << "not judged yet: no answer rather than a guess";
  back.clear();
  link.produce(2 * kNsPerSecond + 1, back);
  gs.on_bytes(back.data(), back.size(), 2 * kNsPerSecond);
  ASSERT_TRUE(gs.take_ack(r));
  EXPECT_EQ(r.result, mav::kResultFailed);
  EXPECT_EQ(link.stats().commands_unanswered, 1u);
}

TEST(GroundLink, TheCompanionsOwnFramesPlayedBackAreNotTheOperator) {
  const auto key = key_of(2);
  GroundLink link(GroundLinkConfig{}, key);
  std::vector<uint8_t> out;
  link.produce(kNsPerSecond, out);  // heartbeat and status, signed
  ASSERT_FALSE(out.empty());
  // The companion signs with its own link id, not the ground's.
  mav::Parser p;
  p.push(out.data(), out.size());
  mav::Frame f;
  ASSERT_TRUE(p.next(f));
  EXPECT_TRUE(f.is_signed);
  EXPECT_EQ(f.link_id, ground::kCompanionLinkId);
  EXPECT_NE(ground::kCompanionLinkId, ground::kGroundLinkId);
  // A looped radio: every frame comes straight back.
  link.on_bytes(out.data(), out.size(), 2 * kNsPerSecond);
  EXPECT_EQ(link.stats().last_heard_ns, 0) << "the operator watchdog must not be fed";
  EXPECT_GT(link.stats().own_frames_ignored, 0u);
  EXPECT_EQ(link.stats().rejected, 0u) << "validly signed: ignored, not counted as forged";
}

TEST(GroundLink, TheSigningTimestampNeverGoesBackAcrossARestart) {
  const auto key = key_of(3);
  const fs::path file = fs::temp_directory_path() / "homeward-signing.timestamp";
  fs::remove(file);
  EXPECT_FALSE(read_signing_timestamp(file.string()).has_value()) << "first start: none";
  // A companion whose clock is far ahead of the next one's (no RTC: it restarts near 1970).
  uint64_t sent = 0;
  {
    GroundLink link(GroundLinkConfig{}, key);
    link.restore_signing_timestamp(50'000'000'000ull);
    std::vector<uint8_t> out;
    link.produce(kNsPerSecond, out);
    sent = link.signing_timestamp();
    write_signing_timestamp(file.string(), sent);
  }
  ASSERT_EQ(read_signing_timestamp(file.string()), std::optional<uint64_t>(sent));
  GroundLink restarted(GroundLinkConfig{}, key);
  restarted.restore_signing_timestamp(*read_signing_timestamp(file.string()) +
                                      kSigningRestoreMargin);
  std::vector<uint8_t> out;
  restarted.produce(kNsPerSecond, out);
  EXPECT_GT(restarted.signing_timestamp(), sent + kSigningRestoreMargin - 1);
  // A corrupt file is reported with its path and left as it is.
  std::ofstream(file) << "not a number\n";
  try {
    read_signing_timestamp(file.string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos);
  }
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "not a number");
}

TEST(GroundLink, RejectsUnsignedWronglySignedAndReplayedCommands) {
  const auto key = key_of(1);
  GroundLink link(GroundLinkConfig{}, key);
  int64_t t = kNsPerSecond;
  // Unsigned: a ground station without the key.
  {
    mav::Encoder plain(255, 190);
    mav::CommandLong c;
    c.command = ground::kCmdReturnToLaunch;
    c.target_system = 1;
    c.target_component = 191;
    uint8_t buf[mav::kMaxFrameLength];
    const std::size_t n = plain.encode(c, buf);
    link.on_bytes(buf, n, t);
  }
  EXPECT_TRUE(drain(link).empty());
  EXPECT_EQ(link.stats().unsigned_rejected, 1u);
  // Signed with another key.
  {
    GroundStation forger(key_of(2));
    std::vector<uint8_t> bytes;
    forger.encode_command(ipc::CommandType::kReleaseToPilot, bytes);
    link.on_bytes(bytes.data(), bytes.size(), t);
  }
  EXPECT_TRUE(drain(link).empty());
  EXPECT_EQ(link.stats().bad_signatures, 1u);
  // Replayed: a genuine command recorded off the air and sent again.
  GroundStation gs(key);
  std::vector<uint8_t> genuine;
  gs.encode_command(ipc::CommandType::kHold, genuine);
  link.on_bytes(genuine.data(), genuine.size(), t);
  EXPECT_EQ(drain(link), std::vector<ipc::CommandType>{ipc::CommandType::kHold});
  link.on_bytes(genuine.data(), genuine.size(), t + kNsPerSecond);
  EXPECT_TRUE(drain(link).empty());
  EXPECT_EQ(link.stats().replays, 1u);
  EXPECT_EQ(link.stats().rejected, 3u);
  EXPECT_EQ(link.stats().commands_accepted, 1u);
  // The rejections are reported to the operator.
  std::vector<uint8_t> back;
  link.produce(t + 2 * kNsPerSecond, back);
  gs.on_bytes(back.data(), back.size(), t);
  ASSERT_FALSE(gs.vehicle().texts.empty());
  EXPECT_NE(gs.vehicle().texts.back().find("rejected"), std::string::npos);
  EXPECT_FLOAT_EQ(gs.vehicle().values.at(ground::kRejected), 3.0f);
}

TEST(GroundLink, StatusFitsATelemetryRadioAtTheDefaultRate) {
  const auto key = key_of(3);
  GroundLinkConfig config;
  GroundLink link(config, key);
  GroundStation gs(key);
  GroundStatus st;
  st.control.state = ipc::ControlState::kReturn;
  st.control.cross_track_m = 0.42;
  st.control.distance_to_home_m = 123.0;
  st.phase = ipc::Phase::kReturn;
  st.localized = true;
  st.inliers = 512;
  link.set_status(st);
  std::vector<uint8_t> out;
  uint64_t bytes = 0;
  const int64_t duration = 60 * kNsPerSecond;
  for (int64_t t = 0; t < duration; t += 10 * kNsPerMs) {
    if (t % (10 * kNsPerSecond) == 0) {  // a state change every 10 s
      link.on_transition(Transition{t, State::kReturn, State::kHold, Cause::kSnapshotStale}, t);
    }
    out.clear();
    link.produce(t, out);
    bytes += out.size();
    gs.on_bytes(out.data(), out.size(), t);
  }
  const double per_second = static_cast<double>(bytes) / 60.0;
  std::printf("ground link at %.0f Hz status: %.0f B/s\n", config.status_rate_hz, per_second);
  EXPECT_LT(per_second, 2000.0);
  EXPECT_EQ(gs.vehicle().state, ipc::ControlState::kReturn);
  EXPECT_FLOAT_EQ(gs.vehicle().values.at(ground::kInliers), 512.0f);
  EXPECT_NEAR(gs.vehicle().values.at(ground::kCrossTrack), 0.42f, 1e-6);
  EXPECT_EQ(gs.vehicle().rejected, 0u);
}

TEST(GroundLink, RefusesAKeyFileOthersCanRead) {
  const fs::path p = fs::temp_directory_path() / "homeward-test-ground.key";
  std::ofstream(p) << std::string(64, 'a') << "\n";
  fs::permissions(p, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read,
                  fs::perm_options::replace);
  EXPECT_THROW(read_signing_key_file(p.string()), std::runtime_error);
  fs::permissions(p, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace);
  EXPECT_NO_THROW(read_signing_key_file(p.string()));
  std::ofstream(p) << "not-a-key\n";
  EXPECT_THROW(read_signing_key_file(p.string()), std::runtime_error);
  fs::remove(p);
}

// A FIFO hung both homeward-gcs and homeward-control in read (it passed the mode check), and a
// link to /dev/zero was answered "chmod 600 it": neither is a key file, and each says so at once.
TEST(GroundLink, AKeyFileThatIsNotARegularFileIsRefusedWithoutBlocking) {
  const fs::path fifo = fs::temp_directory_path() / "homeward-test-ground.fifo";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    read_signing_key_file(fifo.string());
    ADD_FAILURE() << "a FIFO was taken for a key";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  fs::remove(fifo);
  const fs::path link = fs::temp_directory_path() / "homeward-test-ground-zero.key";
  fs::remove(link);
  fs::create_symlink("/dev/zero", link);
  try {
    read_signing_key_file(link.string());
    ADD_FAILURE() << "/dev/zero was taken for a key";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).find("chmod"), std::string::npos) << e.what();
  }
  fs::remove(link);
  // And the mode of a file others can read is said the way chmod takes it.
  const fs::path p = fs::temp_directory_path() / "homeward-test-ground-mode.key";
  std::ofstream(p) << std::string(64, 'a') << "\n";
  fs::permissions(p,
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                      fs::perms::others_read,
                  fs::perm_options::replace);
  try {
    read_signing_key_file(p.string());
    ADD_FAILURE() << "a key others can read was taken";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("mode 644"), std::string::npos) << e.what();
  }
  fs::remove(p);
}

TEST(GroundLink, WorksOverRealUdpSockets) {
  const auto key = key_of(4);
  GroundLink link(GroundLinkConfig{}, key);
  GroundStation gs(key);
  drivers::UdpSocket vehicle("127.0.0.1:0");
  drivers::UdpSocket station("127.0.0.1:0");
  station.set_peer("127.0.0.1:" + std::to_string(vehicle.local_port()));
  std::vector<uint8_t> bytes;
  gs.encode_command(ipc::CommandType::kReturn, bytes);
  ASSERT_TRUE(station.send(bytes.data(), bytes.size()));
  uint8_t buf[2048];
  const std::size_t n = vehicle.receive(buf, sizeof(buf), 1000);
  ASSERT_GT(n, 0u);
  link.on_bytes(buf, n, kNsPerSecond);
  ipc::OperatorCommand c;
  ASSERT_TRUE(link.take_command(c));
  EXPECT_EQ(c.type, ipc::CommandType::kReturn);
  GroundStatus st;  // control's verdict on it
  st.control.verdicts[0] = ipc::ControlStatus::Verdict{c.sequence, c.source, 0, 0};
  st.control.verdict_count = 1;
  link.set_status(st);
  std::vector<uint8_t> back;
  link.produce(kNsPerSecond, back);
  ASSERT_TRUE(vehicle.send(back.data(), back.size()));  // answers where the command came from
  const std::size_t m = station.receive(buf, sizeof(buf), 1000);
  ASSERT_GT(m, 0u);
  gs.on_bytes(buf, m, kNsPerSecond);
  CommandResult r;
  EXPECT_TRUE(gs.take_ack(r));
}

using test::three_waypoints;

// The operator's upload reaches the companion whole, and what the autopilot then made of it
// comes back to the operator as a status line.
TEST(GroundLink, AWaypointMissionFromTheGroundIsRelayedAndItsOutcomeReported) {
  const auto key = key_of(4);
  GroundLink link(GroundLinkConfig{}, key);
  GroundStation gs(key);
  const auto mission = three_waypoints();
  int64_t t = kNsPerSecond;
  gs.upload_mission(mission, t);
  drivers::mission::Mission relayed;
  bool got = false;
  for (int step = 0; step < 100 && !got; ++step, t += 20 * kNsPerMs) {
    std::vector<uint8_t> up, down;
    gs.poll(t, up);
    link.on_bytes(up.data(), up.size(), t);
    got = link.take_mission(relayed);
    link.produce(t, down);
    gs.on_bytes(down.data(), down.size(), t);
  }
  ASSERT_TRUE(got);
  ASSERT_EQ(relayed.count, 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(relayed.items[i].x, mission.items[i].x);
    EXPECT_EQ(relayed.items[i].y, mission.items[i].y);
  }
  EXPECT_EQ(gs.take_mission_result(), std::optional<uint8_t>(drivers::mission::kResultAccepted));
  EXPECT_EQ(link.stats().missions_received, 1u);
  link.on_mission_result(drivers::mission::kResultUnsupported, 3);
  std::vector<uint8_t> down;
  link.produce(t, down);
  gs.on_bytes(down.data(), down.size(), t);
  ASSERT_FALSE(gs.vehicle().texts.empty());
  EXPECT_EQ(gs.vehicle().texts.back(), "mission: autopilot refused it: unsupported command");
}

TEST(GroundLink, AnUnsignedMissionUploadIsRejectedAndStartsNothing) {
  const auto key = key_of(5);
  GroundLink link(GroundLinkConfig{}, key);
  mav::Encoder plain(255, 190);
  mav::MissionCount c;
  c.count = 3;
  c.target_system = 1;
  c.target_component = 191;
  uint8_t buf[mav::kMaxFrameLength];
  const std::size_t n = plain.encode(c, buf);
  link.on_bytes(buf, n, kNsPerSecond);
  std::vector<uint8_t> down;
  link.produce(kNsPerSecond, down);
  GroundStation gs(key);
  gs.on_bytes(down.data(), down.size(), kNsPerSecond);
  EXPECT_EQ(link.stats().unsigned_rejected, 1u);
  drivers::mission::Mission m;
  EXPECT_FALSE(link.take_mission(m));
  // No MISSION_REQUEST_INT went back: the companion did not start a transfer.
  mav::Parser p;
  p.push(down.data(), down.size());
  mav::Frame f;
  while (p.next(f)) {
    EXPECT_NE(f.msgid, mav::MissionRequestInt::kId);
  }
}

}  // namespace
}  // namespace homeward::control
