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

}  // namespace homeward::test
