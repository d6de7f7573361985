#include "homeward/drivers/mavlink/status_text_assembler.hpp"

#include <cstring>

namespace homeward::drivers::mavlink {

namespace {

std::string trimmed(std::string s) {
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\n' || s.back() == '\r')) {
    s.pop_back();
  }
  return s;
}

}  // namespace

bool StatusTextAssembler::push(const StatusText& t, std::string& line) {
  const std::size_t n = strnlen(t.text, sizeof(t.text));
  if (t.id == 0) {
    line = trimmed(std::string(t.text, n));
    return true;
  }
  if (t.id != id_ || t.chunk_seq != next_chunk_) {
    text_.clear();
    id_ = 0;
    next_chunk_ = 0;
    if (t.chunk_seq != 0) {
      return false;  // a chunk after a gap
    }
  }
  id_ = t.id;
  next_chunk_ = static_cast<uint8_t>(t.chunk_seq + 1);
  text_.append(t.text, n);
  if (n == sizeof(t.text)) {
    return false;  // more to come
  }
  line = trimmed(std::move(text_));
  text_.clear();
  id_ = 0;
  next_chunk_ = 0;
  return true;
}

}  // namespace homeward::drivers::mavlink
