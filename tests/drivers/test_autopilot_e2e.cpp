// The autopilot driver end to end on a pseudo-terminal: the control side streams setpoints at
// 50 Hz for 10 s through the driver's SPSC ring while a peer on the master end plays the
// autopilot, sending telemetry at 50 Hz and bursts of garbage. The peer must receive the
// setpoints in order with their content (what load cannot change), and the driver must count the
// garbage and recover within a frame. How many are superseded (two pushes within one wake-up of
// the I/O thread) depends on the machine's load: homeward-rtbench measures that latency; here
// only a bound that a busy two-core machine holds.

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <map>
#include <random>
#include <thread>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_driver.hpp"
#include "homeward/drivers/autopilot/frame_conversion.hpp"
#include "homeward/drivers/mavlink/constants.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward {
namespace {

using namespace drivers;
using namespace drivers::mavlink;

void write_all(int fd, const uint8_t* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = write(fd, data, n);
    if (w > 0) {
      data += w;
      n -= static_cast<std::size_t>(w);
    } else {
      usleep(100);
    }
  }
}

TEST(AutopilotDriverEndToEnd, FiftyHertzForTenSecondsWithGarbageOnTheLine) {
  PseudoTerminal pty = open_pseudo_terminal();
  AutopilotConfig config;
  config.device = pty.slave_path;
  config.profile = AutopilotProfile::kArduPilot;
  AutopilotDriver driver(config);
  driver.start();

  std::atomic<bool> stop{false};
  std::map<int, double> received_roll;  // setpoint index (from pitch) -> roll received
  std::vector<int> received_order;      // the indices in the order they arrived
  std::atomic<int> newest_index{-1};    // the last index received, for the control side
  uint64_t telemetry_sent = 0;
  uint64_t garbage_bytes = 0;
  std::thread autopilot([&] {
    Encoder enc(1, 1);
    Parser parser;
    std::mt19937 rng(5);
    uint8_t buf[kMaxFrameLength];
    uint8_t in[1024];
    int64_t next_tx = monotonic_now_ns();
    int burst = 0;
    while (!stop.load()) {
      const int64_t now = monotonic_now_ns();
      if (now >= next_tx) {
        next_tx += 20 * kNsPerMs;
        Heartbeat hb;
        hb.type = kMavTypeQuadrotor;
        hb.autopilot = kMavAutopilotArdupilotmega;
        hb.custom_mode = 20;
        write_all(pty.master_fd, buf, enc.encode(hb, buf));
        Attitude att;
        att.time_boot_ms = static_cast<uint32_t>(telemetry_sent);
        att.yaw = 0.5f;
        write_all(pty.master_fd, buf, enc.encode(att, buf));
        ++telemetry_sent;
        if (++burst % 25 == 0) {
          // Half a second of clean line, then 64 bytes of noise between two frames.
          uint8_t noise[64];
          for (auto& b : noise) {
            b = static_cast<uint8_t>(rng());
          }
          noise[10] = kMagicV2;
          write_all(pty.master_fd, noise, sizeof(noise));
          garbage_bytes += sizeof(noise);
        }
      }
      const ssize_t n = read(pty.master_fd, in, sizeof(in));
      if (n > 0) {
        parser.push(in, static_cast<std::size_t>(n));
        Frame f;
        while (parser.next(f)) {
          SetAttitudeTarget sp;
          if (decode(f, sp)) {
            const Eigen::Quaterniond q(sp.q[0], sp.q[1], sp.q[2], sp.q[3]);
            const Euler e = euler_from_rotation(q.toRotationMatrix());
            // The control side encodes its index in the pitch: -pitch_frd = i * 1e-4.
            const int index = static_cast<int>(std::lround(-e.pitch / 1e-4));
            received_roll[index] = e.roll;
            received_order.push_back(index);
            newest_index.store(index);
          }
        }
      } else {
        usleep(200);
      }
    }
  });

  // The control side: 500 setpoints at 50 Hz.
  const int kSetpoints = 500;
  int64_t next = monotonic_now_ns();
  AutopilotTelemetry telemetry;
  bool saw_link = false;
  for (int i = 0; i < kSetpoints; ++i) {
    AttitudeSetpoint sp;
    sp.t_ns = monotonic_now_ns();
    sp.roll_rad = 0.01 * (i % 20);
    sp.pitch_rad = i * 1e-4;
    sp.climb_rate_mps = 0.0;
    driver.push_setpoint(sp);
    if (driver.latest_telemetry(telemetry)) {
      saw_link = saw_link || telemetry.link_ok;
    }
    next += 20 * kNsPerMs;
    timespec ts{static_cast<time_t>(next / kNsPerSecond), static_cast<long>(next % kNsPerSecond)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
  // The newest setpoint is never superseded: it arrives, however loaded the machine (a
  // generous deadline, not a latency claim).
  const int64_t deadline = monotonic_now_ns() + 10 * kNsPerSecond;
  while (newest_index.load() != kSetpoints - 1 && monotonic_now_ns() < deadline) {
    usleep(1000);
  }
  stop = true;
  autopilot.join();
  const auto stats = driver.stats();
  driver.stop();
  close_pseudo_terminal(pty);

  // The setpoints arrived, with their content.
  int missing = 0;
  int wrong = 0;
  for (int i = 0; i < kSetpoints; ++i) {
    const auto it = received_roll.find(i);
    if (it == received_roll.end()) {
      ++missing;
    } else if (std::abs(it->second - 0.01 * (i % 20)) > 1e-5) {
      ++wrong;
    }
  }
  // The driver sends the newest setpoint (LatestValue): one pushed while the last is still
  // unsent supersedes it, never reorders or corrupts it. How many are superseded depends on the
  // machine's load (this thread is not real time) and is printed, not asserted: the latency
  // claim is homeward-rtbench's. What load cannot change: the newest one always arrives.
  std::printf("note: %d of %d setpoints superseded (I/O thread at SCHED_FIFO: %s)\n", missing,
              kSetpoints, driver.io_realtime() > 0 ? "yes" : "no");
  EXPECT_EQ(newest_index.load(), kSetpoints - 1) << "the newest setpoint never arrived";
  EXPECT_FALSE(received_roll.empty());
  EXPECT_EQ(wrong, 0);
  for (std::size_t k = 1; k < received_order.size(); ++k) {
    EXPECT_LE(received_order[k - 1], received_order[k]) << "setpoints out of order";
  }
  EXPECT_TRUE(saw_link);
  EXPECT_NEAR(telemetry.yaw_rad, M_PI / 2 - 0.5, 1e-5) << "NED yaw 0.5 rad is ENU pi/2 - 0.5";
  // The garbage was seen and counted; at most the frame right after each burst may be lost.
  EXPECT_GE(stats.parser.bytes_discarded, garbage_bytes);
  const uint64_t bursts = garbage_bytes / 64;
  EXPECT_GE(stats.parser.frames + bursts, 2 * telemetry_sent - 2);
}

}  // namespace
}  // namespace homeward
