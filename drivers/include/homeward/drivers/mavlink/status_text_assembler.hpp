#pragma once
// MAVLink's long STATUSTEXT put back together (common.xml, STATUSTEXT's id and chunk_seq): a
// text of more than 50 characters comes as chunks under one non-zero id, numbered from 0; the
// chunk with a NUL in its text is the last. PX4 v1.15 sends its long messages so ("Arming
// denied: Resolve system health failures firs" + "t"), and ends many with a tab.
//
// A lost chunk loses its line and never shows a wrong one: chunks after the gap are dropped
// until the next line begins. One assembler per sender (system and component).

#include <cstdint>
#include <string>

#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward::drivers::mavlink {

class StatusTextAssembler {
 public:
  /// Takes one STATUSTEXT; true when it completes a line, which is then in `line` without the
  /// trailing white space.
  bool push(const StatusText& t, std::string& line);

 private:
  uint16_t id_ = 0;  // the long text being put together (0: none)
  uint8_t next_chunk_ = 0;
  std::string text_;
};

}  // namespace homeward::drivers::mavlink
