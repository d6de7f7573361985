#pragma once
// The bench's operator at the ground station: the same GroundStation as homeward-gcs, on a
// real UDP socket on loopback, with a fresh signing key per mission (written 0600 and read back
// through the check homeward-control applies). Both mission runners drive the vehicle only
// through it: the route goes up as a waypoint file with the mission protocol, then
// MISSION_START, learn and return as signed commands, with the heartbeat the companion's
// operator-link watchdog listens for.

#include <cstdint>
#include <string>
#include <vector>

#include "homeward/drivers/mission/mission_protocol.hpp"
#include "homeward/drivers/udp/udp_socket.hpp"
#include "homeward/gcs/ground_station.hpp"
#include "homeward/ipc/operator_command.hpp"

namespace homeward::hil {

/// Writes a random 32-byte signing key as 64 hex digits, mode 0600, and reads it back.
drivers::mavlink::SecretKey write_ground_key(const std::string& path);

class ScriptedOperator {
 public:
  /// key_path: where the key goes (the companion reads the same file).
  explicit ScriptedOperator(const std::string& key_path);

  const drivers::mavlink::SecretKey& key() const { return key_; }
  const std::string& key_path() const { return key_path_; }
  uint16_t port() const { return socket_.local_port(); }
  void set_vehicle(const std::string& host_port) { socket_.set_peer(host_port); }

  /// Once per tick of the runner: what the vehicle sent comes in; the heartbeat (1 Hz) and the
  /// replies of a mission upload go out, unless the radio link is down.
  void tick(int64_t t, bool link_down);
  void say(ipc::CommandType command);
  /// The route, through a waypoint file at plan_path (as an operator plans it), uploaded.
  void upload_route(const drivers::mission::Mission& route, const std::string& plan_path,
                    int64_t t);
  /// The companion has reported that the autopilot accepted the upload (its STATUSTEXT).
  bool autopilot_accepted() const { return accepted_; }
  /// What the companion said of the firmware's parameters (its STATUSTEXT lines): the values
  /// read ("firmware: NAME=VALUE ..."), and why start-mission is refused, if it is.
  const std::string& firmware_parameters() const { return firmware_parameters_; }
  const std::string& firmware_problem() const { return firmware_problem_; }

  const gcs::GroundStation& station() const { return station_; }
  /// Commands the companion acknowledged as accepted, and refused.
  uint64_t commands_accepted() const { return accepted_commands_; }
  uint64_t commands_refused() const { return refused_commands_; }

 private:
  std::string key_path_;
  drivers::mavlink::SecretKey key_;
  gcs::GroundStation station_;
  drivers::UdpSocket socket_;
  std::vector<uint8_t> out_;
  std::vector<uint8_t> in_;
  int64_t next_heartbeat_ = 0;
  void read_texts(int64_t t);

  uint64_t texts_seen_ = 0;
  bool accepted_ = false;
  std::string firmware_parameters_;
  std::string firmware_problem_;
  int64_t start_retry_ns_ = -1;  // a start-mission the vehicle asked to hear again
  uint64_t accepted_commands_ = 0;
  uint64_t refused_commands_ = 0;
};

}  // namespace homeward::hil
