#pragma once
// A ULog file as @foxglove/ulog (npm; tests/interop/ulog_reader.js) reads it: the independent
// reader homeward's flight logs are checked against. Unavailable (node or the package not
// installed: ./homeward installs both) is a skip with the reason, never a pass.

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace homeward::test {

struct ForeignUlog {
  std::map<std::string, std::string> info;
  std::map<std::string, uint64_t> counts;                                 // data records per topic
  std::map<std::string, std::map<std::string, std::string>> first, last;  // topic -> field
  struct Log {
    std::string level, timestamp, message;
  };
  std::vector<Log> logs;
  int dropouts = -1;
};

/// False with why when the reader is unavailable; otherwise fills out (an error of the reader
/// on the file leaves out.dropouts at -1 and why with its message).
inline bool read_with_foxglove(const std::string& path, ForeignUlog& out, std::string& why) {
  const std::string dir = HOMEWARD_INTEROP_DIR;
  if (std::system("command -v node >/dev/null 2>&1") != 0) {
    why = "node is not installed";
    return false;
  }
  if (!std::ifstream(dir + "/node_modules/@foxglove/ulog/package.json")) {
    why = "@foxglove/ulog is not installed (npm ci --prefix tests/interop)";
    return false;
  }
  const std::string cmd = "node " + dir + "/ulog_reader.js '" + path + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string text;
  char buf[4096];
  while (p != nullptr && std::fgets(buf, sizeof(buf), p) != nullptr) {
    text += buf;
  }
  if (p == nullptr || pclose(p) != 0) {
    why = "the reader failed: " + text;
    return true;
  }
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream in(line);
    std::string kind, a, b;
    in >> kind;
    if (kind == "info") {
      in >> a;
      std::getline(in >> std::ws, b);
      out.info[a] = b;
    } else if (kind == "topic") {
      uint64_t n = 0;
      in >> a >> n;
      out.counts[a] = n;
    } else if (kind == "first" || kind == "last") {
      std::string field, value;
      in >> a >> field >> value;
      (kind == "first" ? out.first : out.last)[a][field] = value;
    } else if (kind == "log") {
      ForeignUlog::Log l;
      in >> l.level >> l.timestamp;
      std::getline(in >> std::ws, l.message);
      out.logs.push_back(l);
    } else if (kind == "dropouts") {
      in >> out.dropouts;
    }
  }
  return true;
}

/// Every record of the given topics (comma-separated), as @foxglove/ulog reads them: per topic,
/// one map of field to value per record, in file order. False with why when the reader is
/// unavailable or failed.
using ForeignRows = std::map<std::string, std::vector<std::map<std::string, double>>>;
inline bool read_rows_with_foxglove(const std::string& path, const std::string& topics,
                                    ForeignRows& out, std::string& why) {
  ForeignUlog probe;
  if (!read_with_foxglove(path, probe, why) || probe.dropouts < 0) {
    return false;
  }
  const std::string cmd = "node " + std::string(HOMEWARD_INTEROP_DIR) + "/ulog_reader.js '" + path +
                          "' --rows " + topics;
  FILE* p = popen(cmd.c_str(), "r");
  std::string line;
  char buf[8192];
  while (p != nullptr && std::fgets(buf, sizeof(buf), p) != nullptr) {
    line += buf;
    if (line.empty() || line.back() != '\n') {
      continue;  // a longer line than the buffer: read on
    }
    std::istringstream in(line);
    std::string kind, topic, pair;
    in >> kind >> topic;
    if (kind == "row") {
      std::map<std::string, double> row;
      while (in >> pair) {
        const auto eq = pair.find('=');
        if (eq != std::string::npos) {
          row[pair.substr(0, eq)] = std::strtod(pair.c_str() + eq + 1, nullptr);
        }
      }
      out[topic].push_back(std::move(row));
    }
    line.clear();
  }
  if (p == nullptr || pclose(p) != 0) {
    why = "the reader failed";
    return false;
  }
  return true;
}

}  // namespace homeward::test
