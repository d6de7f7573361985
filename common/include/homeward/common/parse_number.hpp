#pragma once
// A number that must be the whole of a text (a command-line value, a field of a file). std::stod
// and std::stol take a prefix ("16x" reads as 16) and throw on overflow ("1e400"); these take
// the whole text or give nothing, so that the caller says what was wrong, and where. NaN and
// the infinities parse: whether they are allowed is the caller's to say.

#include <optional>
#include <string>

namespace homeward {

inline std::optional<double> parse_double(const std::string& text) {
  std::size_t used = 0;
  try {
    const double v = std::stod(text, &used);
    return used == text.size() ? std::optional<double>(v) : std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;  // not a number, or beyond double's range
  }
}

inline std::optional<long> parse_long(const std::string& text) {
  std::size_t used = 0;
  try {
    const long v = std::stol(text, &used);
    return used == text.size() ? std::optional<long>(v) : std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace homeward
