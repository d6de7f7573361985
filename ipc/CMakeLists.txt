# ipc: message types, iceoryx publisher/subscriber wrappers, the SPSC ring, RouDi handling.

# The message types alone (fixed-size structs, header-only): for a tool that speaks of
# homeward's messages without iceoryx (the ground station).
add_library(homeward_ipc_messages INTERFACE)
add_library(homeward::ipc_messages ALIAS homeward_ipc_messages)
target_include_directories(homeward_ipc_messages INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_ipc_messages INTERFACE homeward::common)

add_library(homeward_ipc
  src/runtime.cpp
  src/roudi_process.cpp
  src/service_description.cpp
)
add_library(homeward::ipc ALIAS homeward_ipc)
target_include_directories(homeward_ipc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_ipc
  PUBLIC homeward::common iceoryx_posh::iceoryx_posh iceoryx_hoofs::iceoryx_hoofs Threads::Threads
  PRIVATE homeward_warnings)
target_compile_definitions(homeward_ipc PRIVATE
  HOMEWARD_DEFAULT_ROUDI_CONFIG="${HOMEWARD_CONFIG_DIR}/roudi.toml")

add_executable(homeward-ipc-bench tools/ipc_bench.cpp)
target_link_libraries(homeward-ipc-bench PRIVATE homeward::ipc CLI11::CLI11 homeward_warnings)
