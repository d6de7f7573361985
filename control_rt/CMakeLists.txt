# control_rt: the hard-real-time control process: loop runner, path follower, gimbal
# controller, safety monitor, state machine, and the process shell around them.
add_library(homeward_control
  src/transition.cpp
  src/path_follower.cpp
  src/gimbal_controller.cpp
  src/safety_monitor.cpp
  src/state_machine.cpp
  src/mode_authority.cpp
  src/firmware_parameter_check.cpp
  src/perception_mode_selector.cpp
  src/snapshot_gate.cpp
  src/position_uncertainty.cpp
  src/control_config.cpp
  src/control_core.cpp
  src/vehicle_state_builder.cpp
  src/ground_link.cpp
  src/signing_timestamp_file.cpp
  src/rt_loop.cpp
  src/control_loop_body.cpp
  src/loop_sources.cpp
  src/control_log.cpp
  src/rt_readiness.cpp
  src/syscall_counter.cpp
)
add_library(homeward::control ALIAS homeward_control)
target_include_directories(homeward_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_control
  PUBLIC homeward::common homeward::drivers homeward::ipc homeward::flightlog
  PRIVATE homeward_warnings)

# The interposed allocator that counts heap allocations, for the tests and the benchmark only.
add_library(homeward_alloc_counter STATIC src/alloc_counter.cpp)
target_include_directories(homeward_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(HOMEWARD_SANITIZE)
  target_compile_definitions(homeward_alloc_counter PRIVATE HOMEWARD_NO_ALLOC_INTERPOSE)
endif()
target_sources(homeward_control PRIVATE src/control_process.cpp)
target_link_libraries(homeward_control PRIVATE spdlog::spdlog)

add_executable(homeward-control tools/control_main.cpp)
target_link_libraries(homeward-control PRIVATE homeward::control CLI11::CLI11 spdlog::spdlog
                                               homeward_warnings)

