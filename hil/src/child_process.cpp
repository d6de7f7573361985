#include "homeward/hil/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "homeward/common/clock.hpp"

namespace homeward::hil {

namespace {

// This process's environment with `extra` laid over it, built before fork: the child of a
// threaded parent may only make async-signal-safe calls, which setenv is not.
std::vector<std::string> merged_environment(const std::vector<std::string>& extra) {
  std::vector<std::string> env(extra);
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    const std::string name = entry.substr(0, entry.find('='));
    const bool replaced = std::any_of(extra.begin(), extra.end(), [&name](const std::string& x) {
      return x.compare(0, name.size() + 1, name + "=") == 0;
    });
    if (!replaced) {
      env.push_back(entry);
    }
  }
  return env;
}

std::vector<char*> pointers(std::vector<std::string>& strings) {
  std::vector<char*> p;
  for (auto& s : strings) {
    p.push_back(s.data());
  }
  p.push_back(nullptr);
  return p;
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& args, const std::string& log_file,
                           const std::string& working_dir,
                           const std::vector<std::string>& environment)
    : name_(std::filesystem::path(args.at(0)).filename().string()) {
  std::vector<std::string> copy = args;
  std::vector<char*> argv = pointers(copy);
  std::vector<std::string> env = merged_environment(environment);
  std::vector<char*> envp = pointers(env);
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) {
    throw std::runtime_error("cannot start " + args[0]);
  }
  if (pid_ == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) {
      _exit(127);
    }
    const int fd = open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    if (!working_dir.empty() && chdir(working_dir.c_str()) != 0) {
      _exit(126);
    }
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
}

ChildProcess::~ChildProcess() { stop(); }

bool ChildProcess::running() {
  if (pid_ < 0 || exit_code_ >= 0) {
    return false;
  }
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  return true;
}

void ChildProcess::signal(int sig) {
  if (running()) {
    kill(pid_, sig);
  }
}

int ChildProcess::stop(int64_t timeout_ns) {
  if (!running()) {
    return exit_code_;
  }
  kill(pid_, SIGCONT);
  kill(pid_, SIGTERM);
  const int64_t deadline = monotonic_now_ns() + timeout_ns;
  while (running() && monotonic_now_ns() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (running()) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    exit_code_ = 128 + SIGKILL;
  }
  return exit_code_;
}

std::string executable_dir() {
  return std::filesystem::read_symlink("/proc/self/exe").parent_path().string();
}

}  // namespace homeward::hil
