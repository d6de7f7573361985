# drivers: serial, MAVLink 2 and the autopilot driver, CAN transports, DroneCAN and the gimbal
# driver. Knows nothing of VT&R; depends on common (and ipc's SPSC ring) only.
add_library(homeward_drivers
  src/mavlink/sha256.cpp
  src/mavlink/frame.cpp
  src/mavlink/signing_key_file.cpp
  src/mavlink/status_text_assembler.cpp
  src/serial/serial_port.cpp
  src/serial/tcp_stream.cpp
  src/udp/udp_socket.cpp
  src/autopilot/frame_conversion.cpp
  src/autopilot/autopilot_link.cpp
  src/autopilot/telemetry_streams.cpp
  src/autopilot/firmware_parameters.cpp
  src/autopilot/autopilot_driver.cpp
  src/can/can_transport.cpp
  src/can/socketcan_transport.cpp
  src/can/userspace_can_bus.cpp
  src/dronecan/float16.cpp
  src/dronecan/transfer.cpp
  src/dronecan/messages.cpp
  src/gimbal/gimbal_link.cpp
  src/gimbal/gimbal_driver.cpp
  src/mission/mission_protocol.cpp
)
add_library(homeward::drivers ALIAS homeward_drivers)
target_include_directories(homeward_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_drivers
  PUBLIC homeward::common Threads::Threads util
  PRIVATE homeward_warnings)

# Camera sources: a separate target because they need OpenCV (decoding, rectification), which
# the autopilot and gimbal drivers (linked into control) must not pull. They write plain
# buffers: the camera/ folder turns a pair into ipc's StereoFrame.
add_library(homeward_camera
  src/camera/stereo_source.cpp
  src/camera/kitti_source.cpp
  src/camera/euroc_source.cpp
  src/camera/v4l2_source.cpp
  src/camera/stereo_rig.cpp
  src/camera/calibration_file.cpp
)
add_library(homeward::camera ALIAS homeward_camera)
target_include_directories(homeward_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_camera
  PUBLIC homeward::common opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d yaml-cpp homeward_warnings)

