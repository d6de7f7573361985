#include "homeward/common/config.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace homeward {
namespace {

std::string line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) {
    return "";
  }
  return " (line " + std::to_string(mark.line + 1) + ")";
}

std::string text_of(const YAML::Node& node) {
  if (node.IsScalar()) {
    return "'" + node.Scalar() + "'";
  }
  if (node.IsSequence()) {
    return "a list";
  }
  if (node.IsMap()) {
    return "a mapping";
  }
  return "nothing";
}

template <class T>
constexpr const char* type_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "true or false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "a string";
  } else if constexpr (std::is_integral_v<T> && std::is_unsigned_v<T>) {
    return "a non-negative integer";
  } else if constexpr (std::is_integral_v<T>) {
    return "an integer";
  } else if constexpr (std::is_floating_point_v<T>) {
    return "a number";
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    return "a list of strings";
  } else if constexpr (std::is_same_v<T, std::vector<std::vector<double>>>) {
    return "a list of lists of numbers";
  } else {
    return "a list of numbers";
  }
}

std::string text(bool v) { return v ? "true" : "false"; }
std::string text(const std::string& v) { return v; }
std::string text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}
std::string text(float v) { return text(static_cast<double>(v)); }
template <class T, std::enable_if_t<std::is_integral_v<T>, int> = 0>
std::string text(T v) {
  return std::to_string(v);
}
template <class T>
std::string text(const std::vector<T>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    out += (i > 0 ? ", " : "") + text(v[i]);
  }
  return out + "]";
}

}  // namespace

ConfigError::ConfigError(std::string source, std::string key, std::string problem)
    : std::runtime_error(source + ": " + (key.empty() ? std::string() : key + ": ") + problem),
      source_(std::move(source)),
      key_(std::move(key)),
      problem_(std::move(problem)) {}

struct ConfigNode::Impl {
  YAML::Node node;
  std::string source;
  std::string prefix;  // dotted path of this node, "" for the root
  std::shared_ptr<std::set<std::string>> touched;
  std::shared_ptr<std::map<std::string, std::string>> effective;
  std::shared_ptr<std::set<std::string>> absent;
};

ConfigNode::ConfigNode(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

namespace {

// A key given twice in one mapping: yaml-cpp keeps both and lookups see the first, so the second
// was neither used nor validated (a repeated `rate_hz: 5000` went through). Refused, with both
// lines, at any depth.
void refuse_duplicate_keys(const YAML::Node& node, const std::string& source,
                           const std::string& prefix) {
  if (node.IsSequence()) {
    for (const auto& item : node) {
      refuse_duplicate_keys(item, source, prefix);
    }
    return;
  }
  if (!node.IsMap()) {
    return;
  }
  std::map<std::string, int> seen;  // key -> line (1-based)
  for (const auto& kv : node) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    const int line = kv.first.Mark().line + 1;
    if (const auto it = seen.find(key); it != seen.end()) {
      throw ConfigError(source, path,
                        "given twice (lines " + std::to_string(it->second) + " and " +
                            std::to_string(line) + "): say it once");
    }
    seen[key] = line;
    refuse_duplicate_keys(kv.second, source, path);
  }
}

}  // namespace

ConfigNode ConfigNode::parse(const std::string& text, const std::string& source) {
  auto impl = std::make_shared<Impl>();
  impl->source = source;
  impl->touched = std::make_shared<std::set<std::string>>();
  impl->effective = std::make_shared<std::map<std::string, std::string>>();
  impl->absent = std::make_shared<std::set<std::string>>();
  try {
    impl->node = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source, "",
                      "not valid YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                          std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (!impl->node.IsNull() && !impl->node.IsMap()) {
    throw ConfigError(source, "", "the top level must be a mapping of keys to values");
  }
  refuse_duplicate_keys(impl->node, source, "");
  return ConfigNode(std::move(impl));
}

ConfigNode ConfigNode::load_file(const std::string& path) {
  // A directory opens as an empty file (every default silently used), a FIFO blocks.
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    throw ConfigError(path, "", "not a regular file (a configuration is a YAML file)");
  }
  std::ifstream in(path);
  if (!in) {
    throw ConfigError(path, "", "cannot open the file for reading");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse(buffer.str(), path);
}

const std::string& ConfigNode::source() const { return impl_->source; }

std::string ConfigNode::path_of(const std::string& key) const {
  return impl_->prefix.empty() ? key : impl_->prefix + "." + key;
}

bool ConfigNode::has(const std::string& key) const {
  return impl_->node.IsMap() && impl_->node[key].IsDefined() && !impl_->node[key].IsNull();
}

ConfigNode ConfigNode::section(const std::string& key) const {
  auto impl = std::make_shared<Impl>();
  impl->source = impl_->source;
  impl->prefix = path_of(key);
  impl->touched = impl_->touched;
  impl->effective = impl_->effective;
  impl->absent = impl_->absent;
  impl_->touched->insert(impl->prefix);
  if (has(key)) {
    impl->node = impl_->node[key];
    if (!impl->node.IsMap()) {
      throw ConfigError(impl_->source, impl->prefix,
                        "expected a mapping, got " + text_of(impl->node) + line_of(impl->node));
    }
  }
  return ConfigNode(std::move(impl));
}

std::vector<ConfigNode> ConfigNode::sections(const std::string& key) const {
  std::vector<ConfigNode> out;
  const std::string path = path_of(key);
  impl_->touched->insert(path);
  if (!has(key)) {
    return out;
  }
  const YAML::Node list = impl_->node[key];
  if (!list.IsSequence()) {
    throw ConfigError(impl_->source, path,
                      "expected a list of mappings, got " + text_of(list) + line_of(list));
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    auto impl = std::make_shared<Impl>();
    impl->source = impl_->source;
    impl->prefix = path + "[" + std::to_string(i) + "]";
    impl->touched = impl_->touched;
    impl->effective = impl_->effective;
    impl->absent = impl_->absent;
    impl->node = list[i];
    if (!impl->node.IsMap()) {
      throw ConfigError(impl_->source, impl->prefix,
                        "expected a mapping, got " + text_of(impl->node) + line_of(impl->node));
    }
    impl_->touched->insert(impl->prefix);
    out.push_back(ConfigNode(std::move(impl)));
  }
  return out;
}

template <class T>
void ConfigNode::read(const std::string& key, T& value) const {
  const std::string path = path_of(key);
  impl_->touched->insert(path);
  if (has(key)) {
    const YAML::Node child = impl_->node[key];
    try {
      value = child.as<T>();
    } catch (const YAML::Exception&) {
      throw ConfigError(
          impl_->source, path,
          std::string("expected ") + type_name<T>() + ", got " + text_of(child) + line_of(child));
    }
  } else {
    impl_->absent->insert(path);
  }
  (*impl_->effective)[path] = text(value);
}

std::map<std::string, std::string> ConfigNode::effective() const { return *impl_->effective; }

std::set<std::string> ConfigNode::absent_keys() const { return *impl_->absent; }

namespace {
template <std::size_t N>
void read_fixed(const ConfigNode& node, const std::string& key, std::array<double, N>& value) {
  std::vector<double> v(value.begin(), value.end());
  node.read(key, v);
  node.require(v.size() == N, key, "expected a list of " + std::to_string(N) + " numbers");
  std::copy(v.begin(), v.end(), value.begin());
}
}  // namespace

template <>
void ConfigNode::read(const std::string& key, std::array<double, 2>& value) const {
  read_fixed(*this, key, value);
}
template <>
void ConfigNode::read(const std::string& key, std::array<double, 3>& value) const {
  read_fixed(*this, key, value);
}
template <>
void ConfigNode::read(const std::string& key, std::array<double, 4>& value) const {
  read_fixed(*this, key, value);
}

template void ConfigNode::read(const std::string&, bool&) const;
template void ConfigNode::read(const std::string&, int&) const;
template void ConfigNode::read(const std::string&, int64_t&) const;
template void ConfigNode::read(const std::string&, uint32_t&) const;
template void ConfigNode::read(const std::string&, uint64_t&) const;
template void ConfigNode::read(const std::string&, double&) const;
template void ConfigNode::read(const std::string&, float&) const;
template void ConfigNode::read(const std::string&, std::string&) const;
template void ConfigNode::read(const std::string&, std::vector<double>&) const;
template void ConfigNode::read(const std::string&, std::vector<std::string>&) const;
template void ConfigNode::read(const std::string&, std::vector<std::vector<double>>&) const;

void ConfigNode::read_byte(const std::string& key, uint8_t& value, int min, int max) const {
  int v = value;
  read(key, v);
  require(v >= min && v <= max, key,
          "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  value = static_cast<uint8_t>(v);
}

void ConfigNode::require(bool condition, const std::string& key, const std::string& problem) const {
  if (!condition) {
    std::string where;
    if (has(key)) {
      where = line_of(impl_->node[key]);
    }
    throw ConfigError(impl_->source, path_of(key), problem + where);
  }
}

void ConfigNode::reject_unknown_keys() const {
  if (!impl_->node.IsMap()) {
    return;
  }
  const auto& touched = *impl_->touched;
  for (const auto& entry : impl_->node) {
    const std::string key = entry.first.as<std::string>();
    const std::string path = path_of(key);
    if (touched.count(path) == 0) {
      throw ConfigError(impl_->source, path,
                        "unknown key" + line_of(entry.first) +
                            "; it is not a setting here (check its spelling and indentation)");
    }
    if (entry.second.IsMap()) {
      ConfigNode child = section(key);
      child.reject_unknown_keys();
    } else if (entry.second.IsSequence() && entry.second.size() > 0 && entry.second[0].IsMap()) {
      for (const ConfigNode& child : sections(key)) {
        child.reject_unknown_keys();
      }
    }
  }
}

}  // namespace homeward
