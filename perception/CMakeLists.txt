# perception: features, stereo landmarks, VO (MLESAC and a Levenberg-Marquardt pose refiner),
# windowed bundle adjustment, pose graph and storage. OpenCV stays inside a few translation units
# to keep builds lean.
protobuf_generate_cpp(HOMEWARD_MAP_PROTO_SRCS HOMEWARD_MAP_PROTO_HDRS proto/map.proto)
add_library(homeward_perception
  src/features.cpp
  src/stereo_landmarks.cpp
  src/stereo_block_matching.cpp
  src/descriptor_matching.cpp
  src/stereo_front_end.cpp
  src/mlesac.cpp
  src/pose_refiner.cpp
  src/visual_odometry.cpp
  src/motion_triangulation.cpp
  src/localization_chain.cpp
  src/map_localizer.cpp
  src/return_tracker.cpp
  src/return_memory.cpp
  src/return_checkpoint.cpp
  src/checkpoint_writer.cpp
  src/localization_worker.cpp
  src/perception_core.cpp
  src/perception_log.cpp
  src/vehicle_state_history.cpp
  src/trajectory_eval.cpp
  src/pose_graph.cpp
  src/map_store.cpp
  src/map_writer_lock.cpp
  src/stereo_reprojection.cpp
  src/bundle_adjustment.cpp
  src/windowed_refinement.cpp
  ${HOMEWARD_MAP_PROTO_SRCS}
)
add_library(homeward::perception ALIAS homeward_perception)
if(Ceres_FOUND)
  target_sources(homeward_perception PRIVATE src/ceres/ceres_bundle_adjustment.cpp
                                             src/ceres/ceres_pose_refiner.cpp)
  target_link_libraries(homeward_perception PRIVATE Ceres::ceres)
else()
  target_sources(homeward_perception PRIVATE src/ceres_unavailable.cpp)
endif()
target_include_directories(homeward_perception PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_perception
  PUBLIC homeward::common homeward::ipc homeward::flightlog opencv_core
  PRIVATE opencv_features2d opencv_imgproc protobuf::libprotobuf spdlog::spdlog homeward_warnings)
target_include_directories(homeward_perception PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
# Generated protobuf code is not held to the project's warning set.
set_source_files_properties(${HOMEWARD_MAP_PROTO_SRCS} PROPERTIES COMPILE_OPTIONS "-w")

add_executable(homeward-replay tools/replay_main.cpp)
target_link_libraries(homeward-replay PRIVATE homeward::perception homeward::camera_frames CLI11::CLI11
                                              homeward_warnings)

# The perception process (iceoryx in, snapshots out).
add_library(homeward_perception_process src/perception_process.cpp)
target_link_libraries(homeward_perception_process PUBLIC homeward::perception homeward::ipc
                                                  PRIVATE spdlog::spdlog
                                                  PRIVATE homeward_warnings)
add_executable(homeward-perception tools/perception_main.cpp)
target_link_libraries(homeward-perception PRIVATE homeward_perception_process CLI11::CLI11
                                                  spdlog::spdlog homeward_warnings)
