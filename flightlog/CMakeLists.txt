# flightlog: flight logs in PX4's ULog format, written from a non-real-time thread that a
# wait-free ring feeds (the control loop and perception's frame thread never block on a disk).
add_library(homeward_flightlog
  src/ulog_writer.cpp
  src/flight_recorder.cpp
  src/ulog_reader.cpp
)
add_library(homeward::flightlog ALIAS homeward_flightlog)
target_include_directories(homeward_flightlog PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_flightlog PUBLIC homeward::common PRIVATE homeward_warnings)
