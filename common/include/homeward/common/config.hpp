#pragma once
// Configuration: each component has a `Config` struct whose members carry their defaults, and
// reads itself from a YAML node:
//
//   struct Config {
//     double tau_z = 1.0;
//     void read(const ConfigNode& node) { node.read("tau_z", tau_z); }
//     void validate(const ConfigNode& node) const { node.require(tau_z > 0, "tau_z", "must be >
//     0"); }
//   };
//   auto cfg = load_config<Config>("control.yaml", "controller");
//
// A key that is absent keeps its default. A key that is present with the wrong type, a value
// that fails validation, and a key that nothing reads (a typo would otherwise silently fall back
// to the default) all throw ConfigError naming the file, the key and the problem.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace homeward {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string source, std::string key, std::string problem);
  const std::string& source() const { return source_; }
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  std::string key_;
  std::string problem_;
};

class ConfigNode {
 public:
  /// Parses a YAML file. Throws ConfigError if it cannot be read or is not valid YAML.
  static ConfigNode load_file(const std::string& path);
  /// Parses YAML text; `source` names it in errors.
  static ConfigNode parse(const std::string& text, const std::string& source);

  /// True when the key exists in this mapping.
  bool has(const std::string& key) const;
  /// A nested mapping; an absent key gives an empty section (every member keeps its default).
  ConfigNode section(const std::string& key) const;

  /// A list of mappings (each item a section, named "key[i]" in errors); absent: empty.
  std::vector<ConfigNode> sections(const std::string& key) const;

  /// Reads key into value if present; keeps value (the default) if absent. Supported types:
  /// bool, int, int64_t, uint32_t, uint64_t, double, float, std::string, std::vector<double>,
  /// std::vector<std::string>, std::vector<std::vector<double>>, std::array<double, 2|3|4>.
  template <class T>
  void read(const std::string& key, T& value) const;

  /// Reads an integer in [min, max] into a byte (ids, priorities). yaml-cpp would read a
  /// uint8_t as a character, so this goes through int and checks the range.
  void read_byte(const std::string& key, uint8_t& value, int min, int max) const;

  /// Throws ConfigError(source, key, problem) unless condition holds.
  void require(bool condition, const std::string& key, const std::string& problem) const;

  /// Throws ConfigError for the first key below this node that no read() or section() touched.
  void reject_unknown_keys() const;

  /// Every key read so far below this file's root, by dotted path, with the value it took
  /// (the file's, or the default's where the file has none): what a process logs at start,
  /// and what a test compares a shipped file's values against the code's defaults with.
  std::map<std::string, std::string> effective() const;
  /// The keys read so far that the file did not hold (they kept their defaults).
  std::set<std::string> absent_keys() const;

  const std::string& source() const;
  /// The dotted path of key under this node, as errors print it: "controller.tau_z".
  std::string path_of(const std::string& key) const;

 private:
  struct Impl;
  explicit ConfigNode(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

/// Loads a Config from a YAML file (optionally from a section of it), validates it, and rejects
/// unknown keys in what it read.
template <class Config>
Config load_config(const std::string& path, const std::string& section = "") {
  const ConfigNode root = ConfigNode::load_file(path);
  const ConfigNode node = section.empty() ? root : root.section(section);
  Config config;
  config.read(node);
  config.validate(node);
  node.reject_unknown_keys();
  return config;
}

}  // namespace homeward
