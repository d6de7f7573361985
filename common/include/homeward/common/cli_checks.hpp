#pragma once
// Command-line number checks that NaN cannot pass. CLI11's Range and PositiveNumber compare with
// < and >, which a NaN never satisfies, so "--speed nan" got through and a dataset played
// unpaced; these require a finite number inside the range, and say what was expected.

#include <cmath>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "homeward/common/parse_number.hpp"

namespace homeward {

inline CLI::Validator finite_range(double min, double max) {
  char range[96];
  std::snprintf(range, sizeof(range), "[%g, %g]", min, max);
  const std::string expected = range;
  return CLI::Validator(
      [min, max, expected](std::string& text) -> std::string {
        const auto v = parse_double(text);
        if (!v || !std::isfinite(*v) || *v < min || *v > max) {
          return "'" + text + "' is not a number in " + expected;
        }
        return std::string();
      },
      "FLOAT in " + expected);
}

}  // namespace homeward
