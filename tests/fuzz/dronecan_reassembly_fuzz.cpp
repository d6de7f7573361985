// libFuzzer target: arbitrary CAN frames into the DroneCAN transfer receiver and the message
// deserialisers. Input: records of 15 bytes: 4 of identifier (its data type field is steered to
// the accepted types three times in four, so that reassembly, not the type filter, is what gets
// explored), 1 of length, 8 of data, 2 of elapsed milliseconds.

#include <linux/can.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "homeward/drivers/dronecan/messages.hpp"
#include "homeward/drivers/dronecan/transfer.hpp"

using namespace homeward::drivers::dronecan;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  TransferReceiver rx;
  rx.accept(NodeStatus::kId, NodeStatus::kSignature);
  rx.accept(AngularCommand::kId, AngularCommand::kSignature);
  rx.accept(GimbalStatus::kId, GimbalStatus::kSignature);
  int64_t t = 0;
  constexpr size_t kRecord = 15;
  for (size_t off = 0; off + kRecord <= size; off += kRecord) {
    can_frame f{};
    uint32_t id = 0;
    std::memcpy(&id, data + off, 4);
    static constexpr uint16_t kTypes[] = {NodeStatus::kId, AngularCommand::kId, GimbalStatus::kId};
    if ((id & 0xC0000000u) != 0xC0000000u) {
      id = (id & ~0x00FFFF00u & ~CAN_RTR_FLAG & ~CAN_ERR_FLAG) | CAN_EFF_FLAG |
           (static_cast<uint32_t>(kTypes[(id >> 30) % 3]) << 8);
    }
    f.can_id = id;
    f.can_dlc = data[off + 4];  // deliberately unchecked: the receiver must reject > 8
    std::memcpy(f.data, data + off + 5, 8);
    t += static_cast<int64_t>(data[off + 13] | (data[off + 14] << 8)) * 1'000'000;
    Transfer out;
    if (rx.on_frame(f, t, out)) {
      NodeStatus ns;
      AngularCommand ac;
      GimbalStatus gs;
      ns.deserialize(out.payload.data(), out.length);
      ac.deserialize(out.payload.data(), out.length);
      gs.deserialize(out.payload.data(), out.length);
    }
  }
  return 0;
}
