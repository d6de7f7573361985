#pragma once
// The operator's end of the ground link (ground_protocol.hpp), as pure logic: commands out,
// signed; the vehicle's status in. homeward-gcs wraps it in a UDP socket and a terminal, and
// the bench's scripted operator drives missions through it.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/status_text_assembler.hpp"
#include "homeward/drivers/mission/mission_protocol.hpp"
#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/operator_command.hpp"

namespace homeward::gcs {

struct VehicleView {
  bool heard = false;
  int64_t last_heard_ns = 0;
  ipc::ControlState state = ipc::ControlState::kIdle;
  std::map<std::string, float> values;  // NAMED_VALUE_FLOAT by name
  std::vector<std::string> texts;       // STATUSTEXT lines, oldest first (the last 50)
  uint64_t texts_total = 0;             // lines received in all (texts holds the last 50)
  /// The index in texts of the first line after the first `seen` of all received (texts.size()
  /// when none is new; 0 when more came than texts holds).
  std::size_t first_text_after(uint64_t seen) const {
    const uint64_t fresh = texts_total - seen;
    return fresh >= texts.size() ? 0 : texts.size() - static_cast<std::size_t>(fresh);
  }
  uint64_t frames = 0;
  uint64_t rejected = 0;  // frames from the vehicle that failed signing
  uint64_t bytes_in = 0;
};

struct CommandResult {
  uint16_t command = 0;
  uint8_t result = 0;  // MAV_RESULT
};

class GroundStation {
 public:
  /// sysid 255 is the conventional ground station; the vehicle's companion is target.
  GroundStation(const drivers::mavlink::SecretKey& key, uint8_t sysid = 255, uint8_t compid = 190,
                uint8_t target_system = 1, uint8_t target_component = 191);

  /// The frame(s) that carry a command; false for kNone (send heartbeat() instead).
  bool encode_command(ipc::CommandType command, std::vector<uint8_t>& out);
  /// The operator's HEARTBEAT (the link watchdog on the vehicle listens for it).
  void heartbeat(std::vector<uint8_t>& out);
  /// Replies due to what arrived (mission items the companion asked for) and retries: call
  /// after on_bytes() and now and then; appends to out.
  void poll(int64_t now_ns, std::vector<uint8_t>& out);
  void on_bytes(const uint8_t* data, std::size_t n, int64_t now_ns);

  /// Starts uploading a waypoint mission to the companion (the mission protocol), which
  /// relays it to the autopilot; poll() carries the transfer.
  void upload_mission(const drivers::mission::Mission& mission, int64_t now_ns);
  bool mission_uploading() const { return mission_.active(); }
  /// The companion's MAV_MISSION_RESULT for the upload, once.
  std::optional<uint8_t> take_mission_result() { return mission_.take_result(); }
  const VehicleView& vehicle() const { return view_; }
  /// Acknowledgements received, oldest first.
  bool take_ack(CommandResult& out);

  /// Command words of homeward-gcs: learn, return, hold, resume, release, take, mission.
  static std::optional<ipc::CommandType> parse_command(const std::string& word);

 private:
  drivers::mavlink::Encoder encoder_;
  drivers::mavlink::Parser parser_;
  uint8_t target_system_;
  uint8_t target_component_;
  VehicleView view_;
  std::vector<CommandResult> acks_;
  drivers::mission::MissionSender mission_;
  std::vector<uint8_t> replies_;
  drivers::mavlink::StatusTextAssembler texts_;
  void on_text(const drivers::mavlink::StatusText& t);
};

}  // namespace homeward::gcs
