#include "homeward/drivers/dronecan/transfer.hpp"

#include <algorithm>
#include <cstring>

namespace homeward::drivers::dronecan {

uint16_t crc16_ccitt(const uint8_t* data, std::size_t n, uint16_t crc) {
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(data[i]) << 8));
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000u) != 0 ? static_cast<uint16_t>((crc << 1) ^ 0x1021u)
                                 : static_cast<uint16_t>(crc << 1);
    }
  }
  return crc;
}

uint16_t transfer_crc(uint64_t signature, const uint8_t* payload, std::size_t n) {
  uint8_t sig[8];
  for (int i = 0; i < 8; ++i) {
    sig[i] = static_cast<uint8_t>(signature >> (8 * i));
  }
  return crc16_ccitt(payload, n, crc16_ccitt(sig, sizeof(sig)));
}

TransferFrames encode_transfer(uint8_t priority, uint16_t data_type_id, uint8_t source_node,
                               uint8_t transfer_id, uint64_t signature, const uint8_t* payload,
                               std::size_t length) {
  TransferFrames out;
  length = std::min(length, kMaxTransferPayload);
  const uint32_t id = message_id(priority, data_type_id, source_node) | CAN_EFF_FLAG;
  const uint8_t tid = transfer_id & 0x1F;
  if (length <= 7) {
    can_frame& f = out.frames[0];
    f.can_id = id;
    std::memcpy(f.data, payload, length);
    f.data[length] = static_cast<uint8_t>(0xC0 | tid);
    f.can_dlc = static_cast<uint8_t>(length + 1);
    out.count = 1;
    return out;
  }
  // CRC first, then the payload, in chunks of 7 with a tail byte each.
  std::array<uint8_t, kMaxTransferPayload + 2> buffer{};
  const uint16_t crc = transfer_crc(signature, payload, length);
  buffer[0] = static_cast<uint8_t>(crc);
  buffer[1] = static_cast<uint8_t>(crc >> 8);
  std::memcpy(buffer.data() + 2, payload, length);
  const std::size_t total = length + 2;
  bool toggle = false;
  for (std::size_t offset = 0; offset < total; offset += 7) {
    const std::size_t chunk = std::min<std::size_t>(7, total - offset);
    can_frame& f = out.frames[out.count++];
    f.can_id = id;
    std::memcpy(f.data, buffer.data() + offset, chunk);
    const bool start = offset == 0;
    const bool end = offset + chunk >= total;
    f.data[chunk] =
        static_cast<uint8_t>((start ? 0x80 : 0) | (end ? 0x40 : 0) | (toggle ? 0x20 : 0) | tid);
    f.can_dlc = static_cast<uint8_t>(chunk + 1);
    toggle = !toggle;
  }
  return out;
}

void TransferReceiver::accept(uint16_t data_type_id, uint64_t signature) {
  if (find_type(data_type_id) == nullptr && type_count_ < kMaxTypes) {
    types_[type_count_++] = Type{data_type_id, signature};
  }
}

const TransferReceiver::Type* TransferReceiver::find_type(uint16_t id) const {
  for (std::size_t i = 0; i < type_count_; ++i) {
    if (types_[i].id == id) {
      return &types_[i];
    }
  }
  return nullptr;
}

TransferReceiver::Session* TransferReceiver::session_for(uint16_t type, uint8_t node,
                                                         int64_t now_ns) {
  Session* free_slot = nullptr;
  for (auto& s : sessions_) {
    if (s.active && now_ns - s.started_ns > kTransferTimeoutNs) {
      s.active = false;
      ++stats_.timeouts;
    }
    if (s.active && s.data_type_id == type && s.source_node == node) {
      return &s;
    }
    if (!s.active && free_slot == nullptr) {
      free_slot = &s;
    }
  }
  return free_slot;
}

bool TransferReceiver::on_frame(const can_frame& frame, int64_t now_ns, Transfer& out) {
  if ((frame.can_id & CAN_EFF_FLAG) == 0 || (frame.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
    ++stats_.frames_ignored;
    return false;
  }
  if (frame.can_dlc < 1 || frame.can_dlc > CAN_MAX_DLEN) {
    ++stats_.malformed;
    return false;
  }
  const uint32_t id = frame.can_id & CAN_EFF_MASK;
  if ((id & 0x80u) != 0) {
    ++stats_.frames_ignored;  // a service transfer
    return false;
  }
  const auto type_id = static_cast<uint16_t>((id >> 8) & 0xFFFF);
  const Type* type = find_type(type_id);
  if (type == nullptr) {
    ++stats_.frames_ignored;
    return false;
  }
  const auto node = static_cast<uint8_t>(id & 0x7F);
  const uint8_t tail = frame.data[frame.can_dlc - 1];
  const bool start = (tail & 0x80) != 0;
  const bool end = (tail & 0x40) != 0;
  const bool toggle = (tail & 0x20) != 0;
  const uint8_t tid = tail & 0x1F;
  const std::size_t data_length = frame.can_dlc - 1u;

  Session* session = session_for(type_id, node, now_ns);
  if (session == nullptr) {
    ++stats_.malformed;  // more concurrent transfers than sessions
    return false;
  }
  if (start && end) {
    session->active = false;
    if (toggle) {
      ++stats_.malformed;
      return false;
    }
    out.data_type_id = type_id;
    out.source_node = node;
    out.priority = static_cast<uint8_t>((id >> 24) & 0x1F);
    out.transfer_id = tid;
    out.t_ns = now_ns;
    out.length = data_length;
    std::memcpy(out.payload.data(), frame.data, data_length);
    ++stats_.transfers;
    return true;
  }
  if (start) {
    if (toggle || data_length != 7) {
      session->active = false;
      ++stats_.malformed;
      return false;
    }
    session->active = true;
    session->data_type_id = type_id;
    session->source_node = node;
    session->transfer_id = tid;
    session->expected_toggle = true;
    session->started_ns = now_ns;
    session->length = data_length;
    std::memcpy(session->buffer.data(), frame.data, data_length);
    return false;
  }
  if (!session->active || session->transfer_id != tid || session->expected_toggle != toggle ||
      (!end && data_length != 7) || session->length + data_length > session->buffer.size()) {
    if (session->active) {
      session->active = false;
    }
    ++stats_.malformed;
    return false;
  }
  std::memcpy(session->buffer.data() + session->length, frame.data, data_length);
  session->length += data_length;
  session->expected_toggle = !toggle;
  if (!end) {
    return false;
  }
  session->active = false;
  const uint16_t got = static_cast<uint16_t>(session->buffer[0] | (session->buffer[1] << 8));
  const std::size_t payload_length = session->length - 2;
  if (transfer_crc(type->signature, session->buffer.data() + 2, payload_length) != got) {
    ++stats_.crc_errors;
    return false;
  }
  out.data_type_id = type_id;
  out.source_node = node;
  out.priority = static_cast<uint8_t>((id >> 24) & 0x1F);
  out.transfer_id = tid;
  out.t_ns = session->started_ns;
  out.length = payload_length;
  std::memcpy(out.payload.data(), session->buffer.data() + 2, payload_length);
  ++stats_.transfers;
  return true;
}

}  // namespace homeward::drivers::dronecan
