#include "homeward/ipc/runtime.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <set>
#include <stdexcept>
#include <string>

#include <iceoryx_hoofs/log/logmanager.hpp>
#include <iceoryx_posh/runtime/posh_runtime.hpp>

namespace homeward::ipc {

bool roudi_reachable() {
  // RouDi's IPC channel is a Unix datagram socket; connecting to one whose owner is gone (a
  // stale file after a crash) is refused, so this tells a live RouDi from a leftover.
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return false;
  }
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, "/tmp/roudi", sizeof(addr.sun_path) - 1);
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
  close(fd);
  return ok;
}

namespace {

// One process per name on this host, as RouDi allows: a second one is told so and by whom,
// rather than RouDi's answer reaching iceoryx's error handler, which aborts (exit 134). An
// flock is released by the kernel when its holder dies, so a crashed process never blocks its
// restart. Names this process already holds (a runner that starts several missions) pass.
void claim_name(const std::string& name) {
  static std::set<std::string> held;
  if (held.count(name) != 0) {
    return;
  }
  // Not /tmp/NAME.lock: that is iceoryx's own runtime lock.
  const std::string path = "/tmp/" + name + ".instance.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return;  // another user's file: RouDi will still refuse a duplicate, less politely
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {};
    const ssize_t n = ::pread(fd, pid, sizeof(pid) - 1, 0);
    ::close(fd);
    throw std::runtime_error(
        "another " + name + " is already running on this host" +
        (n > 0 ? " (pid " + std::string(pid, static_cast<std::size_t>(n)) + ")" : std::string()) +
        " and registered with RouDi; stop it first (" + path + ")");
  }
  const std::string mine = std::to_string(getpid());
  const bool recorded = ::ftruncate(fd, 0) == 0 && ::pwrite(fd, mine.data(), mine.size(), 0) ==
                                                       static_cast<ssize_t>(mine.size());
  (void)recorded;     // the pid is only for the message a second instance prints
  held.insert(name);  // fd stays open: the lock lasts as long as the process
}

}  // namespace

void init_runtime(const std::string& name) {
  claim_name(name);
  if (!roudi_reachable()) {
    throw std::runtime_error(
        "iceoryx's RouDi is not running: start it (iox-roudi -c config/roudi.toml) or run "
        "through homeward-mission, which starts it");
  }
  iox::log::LogManager::GetLogManager().SetDefaultLogLevel(iox::log::LogLevel::kWarn,
                                                           iox::log::LogLevelOutput::kHideLogLevel);
  iox::runtime::PoshRuntime::initRuntime(
      iox::RuntimeName_t(iox::cxx::TruncateToCapacity, name.c_str()));
}

}  // namespace homeward::ipc
