include(GoogleTest)

# One test executable per library, mirroring the folders.
function(homeward_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main homeward_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${ARG_PROPERTIES}
    ENVIRONMENT "HOMEWARD_DATA=$ENV{HOMEWARD_DATA}")
endfunction()

homeward_test(test_common
  SOURCES common/test_so3.cpp common/test_se3.cpp common/test_clock.cpp common/test_config.cpp
    common/test_spsc_ring.cpp common/test_latest_value.cpp common/test_logging.cpp
    common/test_stereo_camera.cpp
  LIBS homeward::common spdlog::spdlog)

homeward_test(test_ipc
  SOURCES ipc/test_messages.cpp
  LIBS homeward::ipc)

# Tests that need RouDi: one per host, so they hold a lock and never run concurrently.
add_executable(homeward-ipc-test-peer ipc/ipc_test_peer.cpp)
target_link_libraries(homeward-ipc-test-peer PRIVATE homeward::ipc homeward_warnings)
homeward_test(test_ipc_roudi
  SOURCES ipc/test_roudi_ipc.cpp
  LIBS homeward::ipc
  PROPERTIES RESOURCE_LOCK roudi)
target_compile_definitions(test_ipc_roudi PRIVATE
  HOMEWARD_TEST_PEER="$<TARGET_FILE:homeward-ipc-test-peer>")
add_dependencies(test_ipc_roudi homeward-ipc-test-peer)

# The SPSC ring's stress test again under ThreadSanitizer. A plain program rather than a GoogleTest
# suite so that everything in it is instrumented; it fails on any race report (exit code 66).
add_executable(spsc_ring_tsan common/spsc_ring_tsan.cpp)
target_include_directories(spsc_ring_tsan PRIVATE ${PROJECT_SOURCE_DIR}/common/include)
target_compile_options(spsc_ring_tsan PRIVATE -fsanitize=thread -O1 -g)
target_link_options(spsc_ring_tsan PRIVATE -fsanitize=thread)
target_link_libraries(spsc_ring_tsan PRIVATE Threads::Threads homeward_warnings)
add_test(NAME spsc_ring_tsan COMMAND spsc_ring_tsan)
set_tests_properties(spsc_ring_tsan PROPERTIES
  ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1:exitcode=66")

# The StereoFrame constructor test reads chunk bytes the constructor must not touch. GCC's
# lifetime dead-store elimination treats memory before a constructor as dead, which would make
# that read meaningless in a single translation unit; in iceoryx the chunk comes from shared
# memory the compiler cannot see, so the test compiles the way that case behaves.
set_source_files_properties(ipc/test_messages.cpp PROPERTIES COMPILE_OPTIONS -fno-lifetime-dse)

homeward_test(test_drivers
  SOURCES drivers/test_sha256.cpp drivers/test_mavlink.cpp drivers/test_serial.cpp
    drivers/test_frame_conversion.cpp drivers/test_autopilot_link.cpp drivers/test_autopilot_e2e.cpp
    drivers/test_telemetry_streams.cpp drivers/test_firmware_parameters.cpp
    drivers/test_dronecan.cpp drivers/test_can.cpp drivers/test_gimbal.cpp
    drivers/test_mission_protocol.cpp drivers/test_udp_socket.cpp
    drivers/test_status_text_assembler.cpp
  LIBS homeward::drivers)

# Interoperability with node-mavlink, where node is installed (skips cleanly otherwise).
homeward_test(test_mavlink_interop
  SOURCES drivers/test_mavlink_interop.cpp
  LIBS homeward::drivers)
target_compile_definitions(test_mavlink_interop PRIVATE
  HOMEWARD_INTEROP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/interop")

homeward_test(test_camera
  SOURCES drivers/test_camera.cpp drivers/test_camera_bad_input.cpp
  LIBS homeward::camera_frames opencv_imgcodecs)
target_compile_definitions(test_camera PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

homeward_test(test_camera_process
  SOURCES drivers/test_camera_process.cpp
  LIBS homeward::ipc
  PROPERTIES RESOURCE_LOCK roudi)
target_compile_definitions(test_camera_process PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HOMEWARD_CAMERA_BIN="$<TARGET_FILE:homeward-camera>")
add_dependencies(test_camera_process homeward-camera)

# The parsers' fuzz targets, briefly, where clang is installed (the full 60 s runs are
# tests/fuzz/run_fuzzers.sh).
find_program(HOMEWARD_CLANGXX clang++)
if(HOMEWARD_CLANGXX)
  add_test(NAME fuzz_smoke COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzzers.sh 5)
  set_tests_properties(fuzz_smoke PROPERTIES
    ENVIRONMENT "HOMEWARD_FUZZ_DIR=${CMAKE_BINARY_DIR}/fuzz;HOMEWARD_FUZZ_CXX=${HOMEWARD_CLANGXX};HOMEWARD_PROTO_DIR=${CMAKE_BINARY_DIR}/perception"
    TIMEOUT 300)
endif()

# Flight logs (ULog) against @foxglove/ulog, where node is installed (./homeward installs it).
homeward_test(test_flight_log
  SOURCES flightlog/test_flight_log.cpp
  LIBS homeward::flightlog)
target_compile_definitions(test_flight_log PRIVATE
  HOMEWARD_INTEROP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/interop")

homeward_test(test_control
  SOURCES control/test_path_follower.cpp control/test_state_machine.cpp
    control/test_safety_monitor.cpp control/test_control_core.cpp control/test_ground_link.cpp
    control/test_mode_authority.cpp control/test_rt_readiness.cpp
    control/test_perception_mode_selector.cpp control/test_snapshot_gate.cpp
    control/test_vehicle_state_builder.cpp control/test_control_cli.cpp
  LIBS homeward::control homeward::gcs)
target_compile_definitions(test_control PRIVATE HOMEWARD_CONFIG_DIR="${HOMEWARD_CONFIG_DIR}"
  HOMEWARD_CONTROL_BIN="$<TARGET_FILE:homeward-control>")
add_dependencies(test_control homeward-control)

homeward_test(test_gcs
  SOURCES gcs/test_waypoint_file.cpp gcs/test_ground_station_text.cpp
  LIBS homeward::gcs)

homeward_test(test_gcs_tool
  SOURCES gcs/test_gcs_tool.cpp
  LIBS homeward::control homeward::gcs)
target_compile_definitions(test_gcs_tool PRIVATE HOMEWARD_GCS_BIN="$<TARGET_FILE:homeward-gcs>")
add_dependencies(test_gcs_tool homeward-gcs)


homeward_test(test_perception
  SOURCES perception/test_estimation.cpp perception/test_vo_kitti.cpp perception/test_map_store.cpp
    perception/test_map_writer_lock.cpp perception/test_trajectory_eval.cpp
    perception/test_windowed_refinement.cpp perception/test_bundle_adjustment.cpp
    perception/test_motion_triangulation.cpp
    perception/test_localization_chain.cpp perception/test_return_memory.cpp
    perception/test_map_sessions.cpp perception/test_vehicle_state_history.cpp
    perception/test_perception_config.cpp perception/test_feature_matching.cpp
    perception/test_rendered_vo.cpp perception/test_threaded_perception.cpp
    perception/test_features.cpp
  LIBS homeward::perception homeward::camera_frames homeward::hil_sim opencv_imgcodecs)
target_compile_definitions(test_perception PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The hand-written estimators against Ceres (skips where the build has no Ceres).
homeward_test(test_ceres_reference
  SOURCES perception/test_ceres_reference.cpp
  LIBS homeward::perception homeward::camera_frames homeward::hil_sim opencv_imgcodecs)
target_compile_definitions(test_ceres_reference PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

homeward_test(test_replay_return
  SOURCES perception/test_replay_return.cpp perception/test_map_crash.cpp
    perception/test_replay_bad_input.cpp
  LIBS homeward::perception homeward::camera homeward::hil_sim opencv_imgcodecs opencv_imgproc)
# The power cut's witness (tests/perception/power_cut_shim.cpp), preloaded into homeward-replay.
add_library(homeward_power_cut_shim MODULE perception/power_cut_shim.cpp)
target_link_libraries(homeward_power_cut_shim PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(test_replay_return PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HOMEWARD_REPLAY_BIN="$<TARGET_FILE:homeward-replay>"
  HOMEWARD_POWER_CUT_SHIM="$<TARGET_FILE:homeward_power_cut_shim>")
add_dependencies(test_replay_return homeward-replay homeward_power_cut_shim)

homeward_test(test_perception_process
  SOURCES perception/test_perception_process.cpp
  LIBS homeward::perception homeward::ipc homeward::hil_sim opencv_imgcodecs
  PROPERTIES RESOURCE_LOCK roudi)
target_compile_definitions(test_perception_process PRIVATE
  HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HOMEWARD_PERCEPTION_BIN="$<TARGET_FILE:homeward-perception>"
  HOMEWARD_CAMERA_BIN="$<TARGET_FILE:homeward-camera>")
add_dependencies(test_perception_process homeward-perception homeward-camera)

homeward_test(test_hil
  SOURCES hil/test_world_renderer.cpp hil/test_vehicle_gimbal.cpp hil/test_sim_devices.cpp
    hil/test_sitl_bridge.cpp hil/test_shipped_file.cpp hil/test_px4_airframe.cpp hil/test_px4_sitl.cpp
    hil/test_px4_sensors.cpp hil/test_px4_parameter_file.cpp
  LIBS homeward::hil_sim)
# The real loop body through every state against the scripted world, its allocations counted.
homeward_test(test_rt_loop
  SOURCES hil/test_rt_loop.cpp
  LIBS homeward::rt_bench
  PROPERTIES RESOURCE_LOCK roudi)
target_compile_definitions(test_rt_loop PRIVATE
  HOMEWARD_INTEROP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/interop")

homeward_test(test_hil_mission
  SOURCES hil/test_lockstep_mission.cpp hil/test_mission_judge.cpp hil/test_mission_cli.cpp
    hil/test_mission_report.cpp
  LIBS homeward::hil_mission
  PROPERTIES TIMEOUT 600)
target_compile_definitions(test_hil_mission PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HOMEWARD_INTEROP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/interop"
  HOMEWARD_MISSION_BIN="$<TARGET_FILE:homeward-mission>")
add_dependencies(test_hil_mission homeward-mission homeward-render-bench homeward-log)
# ArduPilot SITL on the wall clock beside the deployed processes (homeward-mission --realtime
# --autopilot sitl): the CI route and one fault row. Skips without the firmware binary.
# RUN_SERIAL: the wall-clock runs get the whole machine while ctest -j runs the rest in parallel.
homeward_test(test_realtime_sitl
  SOURCES hil/test_realtime_sitl.cpp
  LIBS homeward::hil_sim
  PROPERTIES RESOURCE_LOCK roudi TIMEOUT 900 RUN_SERIAL TRUE)
target_compile_definitions(test_realtime_sitl PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HOMEWARD_MISSION_BIN="$<TARGET_FILE:homeward-mission>")
add_dependencies(test_realtime_sitl homeward-mission homeward-hil homeward-perception
  homeward-control)
homeward_test(test_fault_matrix
  SOURCES hil/test_fault_matrix.cpp
  LIBS homeward::hil_mission
  PROPERTIES TIMEOUT 300)
target_compile_definitions(test_fault_matrix PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The architecture's boundaries: the ground station apart from control, no product code
# including tests/.
add_test(NAME architecture_boundaries
         COMMAND ${PROJECT_SOURCE_DIR}/tests/architecture/check_boundaries.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})

# One logger per process: no product source logs through spdlog's header-only registry.
add_test(NAME one_logger
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tests/architecture/check_one_logger.py
                 ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})

# No product function longer than 120 lines (scripts/longest_functions.py).
add_test(NAME function_length_limit
         COMMAND ${PROJECT_SOURCE_DIR}/tests/architecture/check_function_length.sh
                 ${PROJECT_SOURCE_DIR})

# The deployment kit's systemd units, read by systemd itself.
add_test(NAME deploy_units_verify
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/verify_units.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(deploy_units_verify PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

# Every shipped tool against hostile input, as a user runs it: a timeout against hangs, an
# address-space limit against runaway allocation, every pre-existing file compared byte for byte.
# It holds the RouDi lock: a tool that wrongly got as far as connecting must not find one.
homeward_test(test_bad_input_suite
  SOURCES bad_input/test_bad_input_suite.cpp
  LIBS opencv_core opencv_imgcodecs opencv_imgproc
  PROPERTIES RESOURCE_LOCK roudi TIMEOUT 900)
target_compile_definitions(test_bad_input_suite PRIVATE
  HOMEWARD_BIN_DIR="$<TARGET_FILE_DIR:homeward-mission>"
  HOMEWARD_CONFIG_DIR="${HOMEWARD_CONFIG_DIR}")
add_dependencies(test_bad_input_suite homeward-mission homeward-render-bench homeward-log
  homeward-replay homeward-control homeward-gcs homeward-camera homeward-perception)
