#include "homeward/flightlog/ulog_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace homeward::flightlog {
namespace {

constexpr uint8_t kMagic[8] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35, 0x01};  // "ULog", v1
constexpr uint8_t kSyncMagic[8] = {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};

}  // namespace

UlogWriter::UlogWriter(const std::string& path, uint64_t start_us) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create the flight log " + path + ": " + std::strerror(errno));
  }
  raw(kMagic, sizeof(kMagic));
  raw(&start_us, sizeof(start_us));
  // Flag bits: no compatible or incompatible flags, no appended data. It must be the first
  // message after the header (a fixed offset for readers).
  uint8_t flags[40] = {};
  message('B', flags, sizeof(flags));
}

UlogWriter::~UlogWriter() {
  if (file_ != nullptr) {
    std::fclose(file_);
  }
}

void UlogWriter::raw(const void* data, std::size_t n) {
  if (std::fwrite(data, 1, n, file_) != n) {
    throw std::runtime_error("cannot write the flight log " + path_ + ": " + std::strerror(errno));
  }
  bytes_ += n;
}

void UlogWriter::message(char type, const uint8_t* payload, std::size_t n) {
  if (n > 0xFFFF) {
    throw std::invalid_argument("ULog message over 65535 bytes");
  }
  const uint16_t size = static_cast<uint16_t>(n);
  uint8_t header[3];
  std::memcpy(header, &size, 2);
  header[2] = static_cast<uint8_t>(type);
  raw(header, sizeof(header));
  raw(payload, n);
}

void UlogWriter::info(const std::string& key, const std::string& value) {
  const std::string typed = "char[" + std::to_string(value.size()) + "] " + key;
  scratch_.assign(1, static_cast<uint8_t>(typed.size()));
  scratch_.insert(scratch_.end(), typed.begin(), typed.end());
  scratch_.insert(scratch_.end(), value.begin(), value.end());
  message('I', scratch_.data(), scratch_.size());
}

void UlogWriter::format(const std::string& format) {
  message('F', reinterpret_cast<const uint8_t*>(format.data()), format.size());
}

void UlogWriter::add_subscription(uint16_t msg_id, const std::string& name, uint8_t multi_id) {
  scratch_.assign(3, 0);
  scratch_[0] = multi_id;
  std::memcpy(scratch_.data() + 1, &msg_id, 2);
  scratch_.insert(scratch_.end(), name.begin(), name.end());
  message('A', scratch_.data(), scratch_.size());
}

void UlogWriter::data(uint16_t msg_id, const uint8_t* payload, std::size_t n) {
  scratch_.resize(2 + n);
  std::memcpy(scratch_.data(), &msg_id, 2);
  std::memcpy(scratch_.data() + 2, payload, n);
  message('D', scratch_.data(), scratch_.size());
}

void UlogWriter::text(char level, uint64_t timestamp_us, const std::string& message_text) {
  scratch_.resize(9);
  scratch_[0] = static_cast<uint8_t>(level);
  std::memcpy(scratch_.data() + 1, &timestamp_us, 8);
  scratch_.insert(scratch_.end(), message_text.begin(), message_text.end());
  message('L', scratch_.data(), scratch_.size());
}

void UlogWriter::dropout(uint16_t duration_ms) {
  uint8_t payload[2];
  std::memcpy(payload, &duration_ms, 2);
  message('O', payload, sizeof(payload));
}

void UlogWriter::sync() { message('S', kSyncMagic, sizeof(kSyncMagic)); }

void UlogWriter::flush() { std::fflush(file_); }

}  // namespace homeward::flightlog
