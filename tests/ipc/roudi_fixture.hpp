#pragma once
// One RouDi and one iceoryx runtime per test process, for the tests that need them (each holds
// the CTest resource lock "roudi"). RouDi is stopped by an atexit handler registered before the
// runtime exists, so that it runs after the runtime's static destructor has unregistered.

#include <gtest/gtest.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/ipc/roudi_process.hpp"
#include "homeward/ipc/runtime.hpp"

extern char** environ;

namespace homeward::test {

inline ipc::RoudiProcess*& roudi_instance() {
  static ipc::RoudiProcess* roudi = nullptr;
  return roudi;
}

inline void stop_roudi() {
  delete roudi_instance();
  roudi_instance() = nullptr;
}

class RoudiTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (roudi_instance() != nullptr) {
      return;
    }
    ipc::RoudiOptions options;
    options.log_file = ::testing::TempDir() + "homeward-test-roudi.log";
    roudi_instance() = new ipc::RoudiProcess(options);
    std::atexit(stop_roudi);
    ipc::init_runtime("homeward-test-" + std::to_string(getpid()));
  }
};

inline pid_t spawn_process(const std::vector<std::string>& args) {
  std::vector<std::string> all = args;
  std::vector<char*> argv;
  for (auto& a : all) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    return -1;
  }
  return pid;
}

/// The process's exit code, or -1 if it did not exit within the timeout (then it is killed).
inline int wait_process(pid_t pid, int64_t timeout_ns) {
  const int64_t deadline = monotonic_now_ns() + timeout_ns;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (monotonic_now_ns() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    usleep(2000);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace homeward::test
