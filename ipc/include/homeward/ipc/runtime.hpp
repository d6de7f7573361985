#pragma once
// Each process that talks through iceoryx registers once with RouDi under a unique name.

#include <string>

namespace homeward::ipc {

/// Registers this process with RouDi (which must be running: see RoudiProcess) and turns
/// iceoryx's own logging down to warnings. Call once per process, before any Publisher or
/// Subscriber, and never before a fork() whose child also uses iceoryx.
void init_runtime(const std::string& name);

}  // namespace homeward::ipc
