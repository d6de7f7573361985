#pragma once
// RouDi, iceoryx's daemon, as a child process: started with homeward's memory-pool
// configuration, waited for until it says it is ready, stopped by its process id. There is one
// RouDi per host; tests that start it hold the CTest resource lock "roudi".

#include <sys/types.h>

#include <cstdint>
#include <string>

namespace homeward::ipc {

struct RoudiOptions {
  std::string executable = "iox-roudi";
  /// TOML memory-pool configuration; empty means default_roudi_config().
  std::string config_file;
  /// Where RouDi's output goes (read to detect readiness and for error messages).
  std::string log_file = "/tmp/homeward-roudi.log";
  int64_t ready_timeout_ns = 10'000'000'000;
  /// RouDi's process-alive monitoring. Off for processes that are stopped on purpose (faults).
  bool monitoring = true;
};

/// $HOMEWARD_ROUDI_CONFIG if set, else the repository's config/roudi.toml.
std::string default_roudi_config();

class RoudiProcess {
 public:
  /// Starts RouDi and returns once it accepts clients. Throws std::runtime_error with the tail
  /// of RouDi's log if it exits or is not ready in time (for example when another RouDi runs).
  explicit RoudiProcess(const RoudiOptions& options = {});
  ~RoudiProcess();
  RoudiProcess(const RoudiProcess&) = delete;
  RoudiProcess& operator=(const RoudiProcess&) = delete;

  /// SIGTERM, then SIGKILL if it has not exited within timeout_ns. Idempotent.
  void stop(int64_t timeout_ns = 5'000'000'000);
  pid_t pid() const { return pid_; }
  bool running();

 private:
  pid_t pid_ = -1;
  std::string log_file_;
};

}  // namespace homeward::ipc
