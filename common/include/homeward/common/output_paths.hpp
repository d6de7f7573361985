#pragma once
// Output paths named on a command line, checked before any work is done, so that a run never
// ends by finding it cannot write its result, and never replaces what it did not make: an
// existing file or a directory that holds files is refused unless the user gives --force.
// Each check throws std::runtime_error naming the option, the path, what is wrong and what is
// expected.

#include <string>

namespace homeward {

/// A file the tool writes: where it exists it must be a regular file, and is replaced only
/// with force; its directory must exist and be writable, and its disk not full.
void check_output_file(const std::string& path, const std::string& option, bool force);

/// A directory the tool writes files into: a new one (its parent writable), or an empty one,
/// or, with force, one that holds files (the tool then replaces only its own); never a file.
/// Its disk must not be full.
void check_output_directory(const std::string& path, const std::string& option, bool force);

}  // namespace homeward
