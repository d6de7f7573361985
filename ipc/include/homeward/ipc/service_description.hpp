#pragma once
// A Topic as iceoryx's ServiceDescription. Out of line on purpose: built from string literals
// the compiler can see into, iceoryx 2.0's fixed string trips a false -Warray-bounds in GCC 12.

#include <iceoryx_posh/capro/service_description.hpp>

#include "homeward/ipc/topics.hpp"

namespace homeward::ipc {

iox::capro::ServiceDescription to_service_description(const Topic& topic);

}  // namespace homeward::ipc
