// Interoperability with an independent MAVLink implementation, node-mavlink (npm), both ways,
// for every message homeward speaks, signed and unsigned. Skips cleanly where node or the
// package is missing (./homeward test installs it when npm is there).

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "hex.hpp"
#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

namespace homeward {
namespace {

using namespace drivers::mavlink;

const std::string kInteropDir = HOMEWARD_INTEROP_DIR;
const std::string kKeyHex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

std::string node_binary() {
  if (const char* env = std::getenv("HOMEWARD_NODE"); env != nullptr && *env != '\0') {
    return env;
  }
  return std::system("command -v node >/dev/null 2>&1") == 0 ? "node" : "";
}

bool peer_available(std::string& why) {
  if (node_binary().empty()) {
    why = "node is not installed";
    return false;
  }
  std::ifstream probe(kInteropDir + "/node_modules/node-mavlink/package.json");
  if (!probe) {
    why = "node-mavlink is not installed (npm ci --prefix tests/interop)";
    return false;
  }
  return true;
}

std::vector<std::string> run_peer(const std::string& mode, const std::string& input) {
  const std::string dir = ::testing::TempDir();
  // Per process: CTest runs the two interop tests side by side, each in its own process.
  const std::string tag = std::to_string(getpid()) + "_" + mode;
  const std::string in = dir + "homeward_interop_in_" + tag + ".txt";
  const std::string out = dir + "homeward_interop_out_" + tag + ".txt";
  std::ofstream(in) << input;
  const std::string cmd = node_binary() + " " + kInteropDir + "/mavlink_peer.js " + mode + " " +
                          kKeyHex + " < " + in + " > " + out;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream result(out);
  std::vector<std::string> lines;
  for (std::string line; std::getline(result, line);) {
    lines.push_back(line);
  }
  return lines;
}

// Field values as text, in the peer's notation.
template <class T>
std::string text_of(const T& v) {
  std::ostringstream s;
  if constexpr (std::is_array_v<T>) {
    using E = std::remove_extent_t<T>;
    if constexpr (std::is_same_v<E, char>) {
      std::size_t n = 0;
      while (n < std::extent_v<T> && v[n] != '\0') {
        ++n;
      }
      return test::to_hex(reinterpret_cast<const uint8_t*>(v), n);
    } else {
      for (std::size_t i = 0; i < std::extent_v<T>; ++i) {
        s << (i ? "," : "") << text_of(v[i]);
      }
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.9g", static_cast<double>(v));
    s << buf;
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    s << v;
  } else {
    s << static_cast<long long>(v);
  }
  return s.str();
}

template <class M>
std::vector<std::pair<std::string, std::string>> fields_of(const M& m) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t i = 0;
  std::apply(
      [&](const auto&... f) {
        ((out.emplace_back(std::string(M::kFields[i].name), text_of(f)), ++i), ...);
      },
      M::tie(const_cast<M&>(m)));
  return out;
}

template <class M>
M sample(std::mt19937& rng) {
  M m;
  std::uniform_int_distribution<int> small(0, 200);
  std::apply(
      [&](auto&... f) {
        auto fill = [&](auto& field) {
          using T = std::remove_cvref_t<decltype(field)>;
          if constexpr (std::is_array_v<T>) {
            using E = std::remove_extent_t<T>;
            for (std::size_t i = 0; i < std::extent_v<T>; ++i) {
              if constexpr (std::is_same_v<E, char>) {
                field[i] = i + 1 < std::extent_v<T> ? static_cast<char>('a' + small(rng) % 26) : 0;
              } else {
                field[i] = static_cast<E>(small(rng) - 100) / 8;
              }
            }
          } else if constexpr (std::is_floating_point_v<T>) {
            field = static_cast<T>(small(rng) - 100) / 8;
          } else if constexpr (std::is_same_v<T, uint64_t>) {
            field = (static_cast<uint64_t>(rng()) << 32) | rng();
          } else if constexpr (std::is_signed_v<T>) {
            field = static_cast<T>(-small(rng));
          } else {
            field = static_cast<T>(rng());
          }
        };
        (fill(f), ...);
      },
      M::tie(m));
  return m;
}

std::map<std::string, std::string> parse_line(const std::string& line, std::string& name) {
  std::istringstream in(line);
  in >> name;
  std::map<std::string, std::string> kv;
  for (std::string token; in >> token;) {
    const auto eq = token.find('=');
    kv[token.substr(0, eq)] = token.substr(eq + 1);
  }
  return kv;
}

bool same_value(const std::string& a, const std::string& b) {
  if (a == b) {
    return true;
  }
  // Numbers (and lists of them) compare numerically: float32 printed by two languages.
  std::stringstream sa(a);
  std::stringstream sb(b);
  std::string ea;
  std::string eb;
  while (std::getline(sa, ea, ',')) {
    if (!std::getline(sb, eb, ',')) {
      return false;
    }
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double x = std::strtod(ea.c_str(), &end_a);
    const double y = std::strtod(eb.c_str(), &end_b);
    if (*end_a != '\0' || *end_b != '\0' || std::abs(x - y) > 1e-6 * std::max(1.0, std::abs(x))) {
      return false;
    }
  }
  return !std::getline(sb, eb, ',');
}

struct Case {
  std::string name;
  std::vector<std::pair<std::string, std::string>> fields;
  std::vector<uint8_t> frame;
  bool sign;
};

template <class M>
void add_case(std::vector<Case>& cases, std::mt19937& rng, Encoder& plain, Encoder& signer) {
  for (int i = 0; i < 2; ++i) {
    const M m = sample<M>(rng);
    const bool sign = i == 1;
    uint8_t buf[kMaxFrameLength];
    const std::size_t n = (sign ? signer : plain).encode(m, buf);
    cases.push_back(Case{std::string(M::kName), fields_of(m), {buf, buf + n}, sign});
  }
}

TEST(MavlinkInterop, NodeMavlinkDecodesEveryMessageWeEncode) {
  std::string why;
  if (!peer_available(why)) {
    GTEST_SKIP() << "skipped: " << why;
  }
  std::mt19937 rng(77);
  Encoder plain(42, 191);
  Encoder signer(42, 191);
  SecretKey key{};
  ASSERT_TRUE(parse_signing_key(kKeyHex, key));
  signer.enable_signing(key, 0);
  std::vector<Case> cases;
  std::apply([&](auto... m) { (add_case<decltype(m)>(cases, rng, plain, signer), ...); },
             AllMessages{});
  std::string input;
  for (const auto& c : cases) {
    input += test::to_hex(c.frame.data(), c.frame.size()) + "\n";
  }
  const auto lines = run_peer("decode", input);
  ASSERT_EQ(lines.size(), cases.size()) << "node-mavlink rejected some frames";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    std::string name;
    auto kv = parse_line(lines[i], name);
    EXPECT_EQ(name, cases[i].name);
    EXPECT_EQ(kv["signed"], cases[i].sign ? "1" : "0") << name;
    if (cases[i].sign) {
      EXPECT_EQ(kv["sig_ok"], "1") << name << ": node-mavlink does not accept our signature";
    }
    for (const auto& [field, value] : cases[i].fields) {
      ASSERT_TRUE(kv.count(field)) << name << " lacks " << field << " in: " << lines[i];
      EXPECT_TRUE(same_value(value, kv[field]))
          << name << "." << field << ": ours " << value << ", node-mavlink " << kv[field];
    }
  }
}

template <class M>
void check_node_frame(const std::string& hex, const std::string& spec_fields, bool sign,
                      const SecretKey& key) {
  const auto bytes = test::from_hex(hex);
  Parser parser;
  parser.enable_signing(key, sign);
  parser.push(bytes.data(), bytes.size());
  Frame f;
  ASSERT_TRUE(parser.next(f)) << M::kName << ": our parser rejected node-mavlink's frame " << hex;
  EXPECT_EQ(f.is_signed, sign);
  M m;
  ASSERT_TRUE(decode(f, m)) << M::kName;
  std::string got;
  for (const auto& [k, v] : fields_of(m)) {
    got += " " + k + "=" + v;
  }
  // Compare field by field, numerically.
  std::string n1;
  std::string n2;
  auto want = parse_line("X" + spec_fields, n1);
  auto have = parse_line("X" + got, n2);
  for (const auto& [k, v] : want) {
    EXPECT_TRUE(same_value(v, have[k]))
        << M::kName << "." << k << ": sent " << v << ", got " << have[k];
  }
}

TEST(MavlinkInterop, WeDecodeEveryMessageNodeMavlinkEncodes) {
  std::string why;
  if (!peer_available(why)) {
    GTEST_SKIP() << "skipped: " << why;
  }
  SecretKey key{};
  ASSERT_TRUE(parse_signing_key(kKeyHex, key));
  std::mt19937 rng(78);
  std::vector<std::pair<std::string, bool>> specs;  // field text, signed
  std::string input;
  int seq = 0;
  const uint64_t now_ms =
      static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count());
  auto add = [&](auto m) {
    using M = decltype(m);
    for (int i = 0; i < 2; ++i) {
      const M s = sample<M>(rng);
      std::string fields;
      for (const auto& [k, v] : fields_of(s)) {
        fields += " " + k + "=" + v;
      }
      const bool sign = i == 1;
      // Signing timestamps (ms) must be recent and increase, or our parser calls them replays.
      const uint64_t ts_ms = now_ms + static_cast<uint64_t>(seq);
      input += std::string(M::kName) + " 1 1 " + std::to_string(seq++ % 256) +
               (sign ? " 1" : " 0") + " " + std::to_string(ts_ms) + fields + "\n";
      specs.emplace_back(fields, sign);
    }
  };
  std::apply([&](auto... m) { (add(m), ...); }, AllMessages{});
  const auto lines = run_peer("encode", input);
  ASSERT_EQ(lines.size(), specs.size());
  std::size_t i = 0;
  auto check = [&](auto m) {
    using M = decltype(m);
    for (int k = 0; k < 2; ++k, ++i) {
      check_node_frame<M>(lines[i], specs[i].first, specs[i].second, key);
    }
  };
  std::apply([&](auto... m) { (check(m), ...); }, AllMessages{});
}

}  // namespace
}  // namespace homeward
