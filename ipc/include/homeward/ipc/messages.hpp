#pragma once
// All messages of DESIGN.md, and the compile-time checks that they can live in shared memory:
// trivially copyable, standard layout, fixed size, with a version field first.

#include <cstddef>
#include <type_traits>

#include "homeward/ipc/control_status.hpp"
#include "homeward/ipc/localization_snapshot.hpp"
#include "homeward/ipc/operator_command.hpp"
#include "homeward/ipc/stereo_frame.hpp"
#include "homeward/ipc/vehicle_state.hpp"

namespace homeward::ipc {

template <class T>
constexpr bool is_message_v = std::is_trivially_copyable_v<T>&& std::is_standard_layout_v<T>&&
    std::is_same_v<decltype(T::kVersion), const uint16_t>;

#define HOMEWARD_CHECK_MESSAGE(T)                                                    \
  static_assert(is_message_v<T>, #T " must be a trivially copyable message");        \
  static_assert(offsetof(T, version) == 0, #T " must start with its version field"); \
  static_assert(std::is_same_v<decltype(T::version), uint16_t>, #T ".version must be uint16_t")

HOMEWARD_CHECK_MESSAGE(StereoFrame);
HOMEWARD_CHECK_MESSAGE(VehicleState);
HOMEWARD_CHECK_MESSAGE(LocalizationSnapshot);
HOMEWARD_CHECK_MESSAGE(OperatorCommand);
HOMEWARD_CHECK_MESSAGE(ControlStatus);
#undef HOMEWARD_CHECK_MESSAGE

// Sizes are part of the contract between processes built at different times.
static_assert(sizeof(StereoFrame) == 1843328, "StereoFrame layout changed: bump kVersion");
static_assert(sizeof(StereoFrame) < (2u << 20), "StereoFrame must fit RouDi's 2 MiB pool");

}  // namespace homeward::ipc
