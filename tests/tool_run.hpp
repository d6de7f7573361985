#pragma once
// Running a shipped executable as a user would, from a test: its exit status and everything it
// printed, and a file's bytes before and after, to show that a refused run touched nothing.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace homeward::test {

struct ToolRun {
  int status = -1;     // the exit status, or -1 if it did not exit (a signal)
  std::string output;  // stdout and stderr together
};

/// Runs `command_line` through the shell.
inline ToolRun run_tool(const std::string& command_line) {
  const std::string out = ::testing::TempDir() + "homeward_tool_run_" +
                          std::to_string(static_cast<long>(getpid())) + ".txt";
  const int rc = std::system((command_line + " > " + out + " 2>&1").c_str());
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text.str()};
}

/// A file's bytes ("" when it cannot be read).
inline std::string file_contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace homeward::test
