# camera: the camera process's side of the message layer. The sources (drivers/camera) write
# pairs into plain buffers and know nothing of homeward's messages; here a pair becomes an
# ipc::StereoFrame, and homeward-camera publishes it to iceoryx.
add_library(homeward_camera_frames src/frame_from_source.cpp)
add_library(homeward::camera_frames ALIAS homeward_camera_frames)
target_include_directories(homeward_camera_frames PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_camera_frames PUBLIC homeward::camera homeward::ipc_messages
                                             PRIVATE homeward_warnings)

add_executable(homeward-camera tools/camera_main.cpp)
target_link_libraries(homeward-camera PRIVATE homeward::camera_frames homeward::ipc CLI11::CLI11
                                              spdlog::spdlog
                                              homeward_warnings)
