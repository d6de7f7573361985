#include "homeward/ipc/roudi_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "homeward/common/clock.hpp"

#ifndef HOMEWARD_DEFAULT_ROUDI_CONFIG
#define HOMEWARD_DEFAULT_ROUDI_CONFIG "config/roudi.toml"
#endif

namespace homeward::ipc {
namespace {

// RouDi 2.0 prints this line once its shared memory is laid out and it accepts registrations.
constexpr const char* kReadyLine = "RouDi is ready for clients";

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string tail(const std::string& text, std::size_t max_chars) {
  return text.size() <= max_chars ? text : "..." + text.substr(text.size() - max_chars);
}

void sleep_ms(int ms) {
  timespec ts{0, static_cast<long>(ms) * 1'000'000L};
  nanosleep(&ts, nullptr);
}

}  // namespace

std::string default_roudi_config() {
  if (const char* env = std::getenv("HOMEWARD_ROUDI_CONFIG"); env != nullptr && *env != '\0') {
    return env;
  }
  return HOMEWARD_DEFAULT_ROUDI_CONFIG;
}

RoudiProcess::RoudiProcess(const RoudiOptions& options) : log_file_(options.log_file) {
  const std::string config =
      options.config_file.empty() ? default_roudi_config() : options.config_file;
  if (access(config.c_str(), R_OK) != 0) {
    throw std::runtime_error("RouDi configuration " + config +
                             " cannot be read: " + std::strerror(errno));
  }
  std::vector<std::string> args = {
      options.executable, "-c", config, "-l", "info", "-m", options.monitoring ? "on" : "off"};
  std::vector<char*> argv;
  for (auto& a : args) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);

  const int log_fd = open(log_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    throw std::runtime_error("cannot write RouDi's log " + log_file_ + ": " + std::strerror(errno));
  }
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) {
    close(log_fd);
    throw std::runtime_error(std::string("fork for RouDi failed: ") + std::strerror(errno));
  }
  if (pid_ == 0) {
    // RouDi must not outlive a test or launcher that dies without stopping it: the next RouDi
    // would find the host taken.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) {
      _exit(127);
    }
    dup2(log_fd, STDOUT_FILENO);
    dup2(log_fd, STDERR_FILENO);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) {
      dup2(devnull, STDIN_FILENO);
    }
    execvp(argv[0], argv.data());
    dprintf(STDERR_FILENO, "cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  close(log_fd);

  const int64_t deadline = monotonic_now_ns() + options.ready_timeout_ns;
  for (;;) {
    const std::string log = read_file(log_file_);
    if (log.find(kReadyLine) != std::string::npos) {
      return;
    }
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error(
          "RouDi exited before it was ready (is another RouDi running?). "
          "Its log, " +
          log_file_ + ":\n" + tail(log, 2000));
    }
    if (monotonic_now_ns() > deadline) {
      stop();
      throw std::runtime_error("RouDi was not ready within the timeout. Its log, " + log_file_ +
                               ":\n" + tail(log, 2000));
    }
    sleep_ms(10);
  }
}

RoudiProcess::~RoudiProcess() { stop(); }

bool RoudiProcess::running() {
  if (pid_ <= 0) {
    return false;
  }
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    pid_ = -1;
    return false;
  }
  return true;
}

void RoudiProcess::stop(int64_t timeout_ns) {
  if (pid_ <= 0) {
    return;
  }
  kill(pid_, SIGTERM);
  const int64_t deadline = monotonic_now_ns() + timeout_ns;
  int status = 0;
  while (waitpid(pid_, &status, WNOHANG) != pid_) {
    if (monotonic_now_ns() > deadline) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      break;
    }
    sleep_ms(5);
  }
  pid_ = -1;
}

}  // namespace homeward::ipc
