#include "homeward/ipc/runtime.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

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

void init_runtime(const std::string& name) {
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
