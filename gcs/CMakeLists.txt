# gcs: the operator's side of the ground link (the ground station, waypoint files,
# homeward-gcs). It speaks MAVLink through drivers and knows homeward's messages by their
# types only: it links no control and no iceoryx code, and the control process none of it.
add_library(homeward_gcs
  src/ground_station.cpp
  src/waypoint_file.cpp
)
add_library(homeward::gcs ALIAS homeward_gcs)
target_include_directories(homeward_gcs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_gcs PUBLIC homeward::common homeward::drivers homeward::ipc_messages
                                   PRIVATE homeward_warnings)

add_executable(homeward-gcs tools/gcs_main.cpp)
target_link_libraries(homeward-gcs PRIVATE homeward::gcs CLI11::CLI11 spdlog::spdlog homeward_warnings)
