#pragma once
// Files the project ships (config/scenarios/, config/ardupilot/) found from wherever the binary
// runs: an installed binary's prefix (PREFIX/bin -> PREFIX/share/homeward), else the source
// tree the binary was built from (compiled in), so that a build folder outside the source tree
// or an installed package finds them as the in-tree build does.

#include <string>

namespace homeward::hil {

/// The path of a shipped file given relative to the source root ("config/scenarios/x.yaml"):
/// the first candidate that exists, else the source tree's (which the caller's error names).
std::string shipped_file(const std::string& relative);

}  // namespace homeward::hil
