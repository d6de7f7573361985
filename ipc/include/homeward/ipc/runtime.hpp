#pragma once
// Each process that talks through iceoryx registers once with RouDi under a unique name.

#include <string>

namespace homeward::ipc {

/// True when a RouDi answers on its well-known socket (/tmp/roudi, iceoryx 2.0's default).
bool roudi_reachable();

/// Registers this process with RouDi and turns iceoryx's own logging down to warnings. Throws
/// std::runtime_error with a clear message when no RouDi is running (iceoryx itself would wait
/// for one). Call once per process, before any Publisher or Subscriber, and never before a
/// fork() whose child also uses iceoryx.
void init_runtime(const std::string& name);

}  // namespace homeward::ipc
