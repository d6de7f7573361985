# common: SE(3)/SO(3) maths, time, configuration loading, the processes' log. Depends on Eigen,
# yaml-cpp and spdlog; yaml-cpp and spdlog's set-up stay inside config.cpp and logging.cpp so
# that users of the headers do not pay for them.
add_library(homeward_common
  src/so3.cpp
  src/se3.cpp
  src/clock.cpp
  src/config.cpp
  src/camera_mount.cpp
  src/euler.cpp
  src/flight_mode.cpp
  src/logging.cpp
  src/output_paths.cpp
  src/realtime_thread.cpp
  src/wake_signal.cpp
)
add_library(homeward::common ALIAS homeward_common)
target_include_directories(homeward_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_common
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp spdlog::spdlog homeward_warnings)
