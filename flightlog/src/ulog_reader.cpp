#include "homeward/flightlog/ulog_reader.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace homeward::flightlog {
namespace {

struct Field {
  std::string type;
  std::string name;
  int count = 1;  // an array's length
};

std::size_t size_of(const std::string& type) {
  if (type == "int8_t" || type == "uint8_t" || type == "bool" || type == "char") return 1;
  if (type == "int16_t" || type == "uint16_t") return 2;
  if (type == "int32_t" || type == "uint32_t" || type == "float") return 4;
  if (type == "int64_t" || type == "uint64_t" || type == "double") return 8;
  return 0;
}

double value_of(const std::string& type, const uint8_t* p) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  if (type == "int8_t") return get(int8_t{});
  if (type == "uint8_t" || type == "bool" || type == "char") return get(uint8_t{});
  if (type == "int16_t") return get(int16_t{});
  if (type == "uint16_t") return get(uint16_t{});
  if (type == "int32_t") return get(int32_t{});
  if (type == "uint32_t") return get(uint32_t{});
  if (type == "float") return get(float{});
  if (type == "int64_t") return get(int64_t{});
  if (type == "uint64_t") return get(uint64_t{});
  return get(double{});
}

// "name:type a;type[3] b;" -> the name and its fields.
std::pair<std::string, std::vector<Field>> parse_format(const std::string& f,
                                                        const std::string& path) {
  const auto colon = f.find(':');
  std::vector<Field> fields;
  std::size_t row_bytes = 0;
  std::size_t at = colon + 1;
  while (colon != std::string::npos && at < f.size()) {
    const auto end = f.find(';', at);
    const std::string item = f.substr(at, end - at);
    at = end == std::string::npos ? f.size() : end + 1;
    const auto space = item.find(' ');
    Field field{item.substr(0, space), item.substr(space + 1), 1};
    if (const auto bracket = field.type.find('['); bracket != std::string::npos) {
      // A data message is at most 65535 bytes: an array that could not fit in one is not one
      // (a 91-byte file declaring float[2000000000] made the reader allocate without bound).
      const std::string digits = field.type.substr(bracket + 1, field.type.find(']') - bracket - 1);
      char* digits_end = nullptr;
      const long count = std::strtol(digits.c_str(), &digits_end, 10);
      if (digits.empty() || *digits_end != '\0' || count < 1 || count > 65535) {
        throw std::runtime_error(path + ": format of " + f.substr(0, colon) + ": field " +
                                 field.name + " has an impossible array length '" + digits + "'");
      }
      field.count = static_cast<int>(count);
      field.type = field.type.substr(0, bracket);
    }
    if (size_of(field.type) == 0) {
      throw std::runtime_error(path + ": nested ULog type " + field.type + " is not supported");
    }
    fields.push_back(field);
    row_bytes += size_of(field.type) * static_cast<std::size_t>(field.count);
    if (row_bytes > 65535) {
      throw std::runtime_error(path + ": format of " + f.substr(0, colon) +
                               " is larger than a ULog message can hold");
    }
  }
  return {f.substr(0, colon), fields};
}

}  // namespace

std::vector<double> UlogTopic::column(const std::string& field) const {
  std::vector<double> out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i] == field) {
      out.reserve(rows.size());
      for (const auto& r : rows) {
        // A row shorter than the subscription's fields (a format redefined after it, a message
        // cut short) has no value there.
        out.push_back(i < r.size() ? r[i] : std::numeric_limits<double>::quiet_NaN());
      }
    }
  }
  return out;
}

UlogLog read_ulog(const std::string& path) {
  // Checked as what it is first: a FIFO would block the read for good, a directory reads empty.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw std::runtime_error(path + ": cannot be read (" + std::strerror(errno) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    throw std::runtime_error(path + ": not a regular file (a flight log is a .ulg file)");
  }
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), {});
  static const uint8_t kMagic[7] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
  if (b.size() < 16 || std::memcmp(b.data(), kMagic, 7) != 0) {
    throw std::runtime_error(path + " is not a ULog file");
  }
  UlogLog log;
  std::memcpy(&log.start_us, b.data() + 8, 8);
  std::map<std::string, std::vector<Field>> formats;
  std::map<uint16_t, std::string> subscriptions;
  for (std::size_t at = 16; at < b.size();) {
    if (at + 3 > b.size()) {
      log.truncated = true;
      break;
    }
    uint16_t size = 0;
    std::memcpy(&size, b.data() + at, 2);
    const char type = static_cast<char>(b[at + 2]);
    const uint8_t* p = b.data() + at + 3;
    if (at + 3 + size > b.size()) {
      log.truncated = true;
      break;
    }
    at += 3 + size;
    if (type == 'F') {
      auto [name, fields] = parse_format(std::string(reinterpret_cast<const char*>(p), size), path);
      formats[name] = fields;
    } else if (type == 'I' && size >= 1 && p[0] < size) {
      const std::string key(reinterpret_cast<const char*>(p + 1), p[0]);
      log.info[key.substr(key.find(' ') + 1)] =
          std::string(reinterpret_cast<const char*>(p + 1 + p[0]), size - 1 - p[0]);
    } else if (type == 'A' && size >= 3) {
      uint16_t id = 0;
      std::memcpy(&id, p + 1, 2);
      subscriptions[id] = std::string(reinterpret_cast<const char*>(p + 3), size - 3);
      UlogTopic& topic = log.topics[subscriptions[id]];
      topic.fields.clear();
      for (const Field& f : formats[subscriptions[id]]) {
        for (int i = 0; i < f.count; ++i) {
          topic.fields.push_back(f.count > 1 ? f.name + "[" + std::to_string(i) + "]" : f.name);
        }
      }
    } else if (type == 'D' && size >= 2) {
      uint16_t id = 0;
      std::memcpy(&id, p, 2);
      const auto sub = subscriptions.find(id);
      if (sub == subscriptions.end()) {
        continue;
      }
      std::vector<double> row;
      std::size_t offset = 2;
      for (const Field& f : formats[sub->second]) {
        for (int i = 0; i < f.count && offset + size_of(f.type) <= size; ++i) {
          row.push_back(value_of(f.type, p + offset));
          offset += size_of(f.type);
        }
      }
      log.topics[sub->second].rows.push_back(std::move(row));
    } else if (type == 'L' && size >= 9) {
      UlogText t;
      t.level = static_cast<char>(p[0]);
      std::memcpy(&t.timestamp_us, p + 1, 8);
      t.message.assign(reinterpret_cast<const char*>(p + 9), size - 9);
      log.texts.push_back(std::move(t));
    } else if (type == 'O') {
      ++log.dropouts;
    }
  }
  return log;
}

}  // namespace homeward::flightlog
