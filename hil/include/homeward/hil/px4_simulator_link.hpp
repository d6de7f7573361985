#pragma once
// The bench's end of PX4's simulator link (simulator_mavlink, src/modules/simulation/
// simulator_mavlink): PX4 is the TCP client of port 4560 + instance and keeps connecting until
// something accepts, so the bench listens before PX4 boots. The bench sends HIL_SENSOR (and
// HIL_GPS), PX4 answers each HIL_SENSOR with one HIL_ACTUATOR_CONTROLS once its modules run;
// while PX4 boots no answer comes (PX4's clock is HIL_SENSOR's time_usec: the bench must keep
// stepping for PX4 to get anywhere). A malformed frame is dropped and counted by the parser.

#include <cstdint>
#include <string>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/simulator_messages.hpp"

namespace homeward::hil {

class Px4SimulatorLink {
 public:
  /// Listens on 127.0.0.1:port. Throws std::runtime_error naming the port if it is taken.
  explicit Px4SimulatorLink(int port);
  ~Px4SimulatorLink();
  Px4SimulatorLink(const Px4SimulatorLink&) = delete;
  Px4SimulatorLink& operator=(const Px4SimulatorLink&) = delete;

  /// Accepts PX4's connection, waiting up to timeout_ms. False if none came.
  bool accept(int timeout_ms);
  bool connected() const { return fd_ >= 0; }

  void send(const drivers::mavlink::HilSensor& m);
  void send(const drivers::mavlink::HilGps& m);
  /// The next HIL_ACTUATOR_CONTROLS, waiting up to timeout_ms (0: only what has arrived).
  /// Throws std::runtime_error if PX4 closed the link.
  bool receive_actuators(drivers::mavlink::HilActuatorControls& out, int timeout_ms);

  uint64_t frames_received() const { return frames_; }
  const drivers::mavlink::ParserStats& parser_stats() const { return parser_.stats(); }

 private:
  template <class M>
  void send_message(const M& m);
  bool read_some(int timeout_ms);

  int port_;
  int listen_fd_ = -1;
  int fd_ = -1;
  drivers::mavlink::Encoder encoder_{1, 1};  // the simulator's ids, as Gazebo's plugin sends
  drivers::mavlink::Parser parser_;
  uint64_t frames_ = 0;
};

}  // namespace homeward::hil
