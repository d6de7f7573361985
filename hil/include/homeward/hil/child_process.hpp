#pragma once
// A child process of the mission runner (homeward-hil, -perception, -control): its output goes
// to a log file, it dies with the runner (PR_SET_PDEATHSIG), and stopping it sends SIGTERM, then
// SIGKILL if it has not exited in time.

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace homeward::hil {

class ChildProcess {
 public:
  /// Starts args[0] (a path) with its arguments, in working_dir if one is given, with this
  /// process's environment plus `environment` ("NAME=value", replacing a variable of that
  /// name). Throws std::runtime_error if fork fails.
  ChildProcess(const std::vector<std::string>& args, const std::string& log_file,
               const std::string& working_dir = "",
               const std::vector<std::string>& environment = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running();
  /// Exit status once it has exited (-1 while running; 128 + signal if killed).
  int exit_code() const { return exit_code_; }
  int stop(int64_t timeout_ns = 5'000'000'000);
  /// Sends a signal (fault injection: SIGKILL a process mid-flight, SIGSTOP to freeze it).
  void signal(int sig);
  pid_t pid() const { return pid_; }
  const std::string& name() const { return name_; }

 private:
  pid_t pid_ = -1;
  int exit_code_ = -1;
  std::string name_;
};

/// The folder of the running executable (where the other homeward programs are built).
std::string executable_dir();

}  // namespace homeward::hil
