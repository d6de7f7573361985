#pragma once
// Reads a ULog file back into columns of numbers, for homeward-log's plots: the formats of
// numeric fields and arrays of them (what homeward writes; nested types are refused), the
// subscriptions, the data, the logged strings and the dropouts. A truncated file (a crash in
// flight) reads up to its last whole message. The tests read homeward's files with an
// independent reader (@foxglove/ulog), never with this one.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace homeward::flightlog {

struct UlogTopic {
  std::vector<std::string> fields;        // in order; an array's elements as name[i]
  std::vector<std::vector<double>> rows;  // one per data message
  /// The column of one field (empty when it has none such).
  std::vector<double> column(const std::string& field) const;
};

struct UlogText {
  char level = '6';
  uint64_t timestamp_us = 0;
  std::string message;
};

struct UlogLog {
  uint64_t start_us = 0;
  std::map<std::string, std::string> info;
  std::map<std::string, UlogTopic> topics;  // by message name
  std::vector<UlogText> texts;
  uint64_t dropouts = 0;
  bool truncated = false;  // the last message was cut short
};

/// Throws std::runtime_error naming the path when it is not a ULog file.
UlogLog read_ulog(const std::string& path);

}  // namespace homeward::flightlog
