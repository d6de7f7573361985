# hil: the hardware-in-the-loop bench (world, renderer, vehicle, simulated autopilot and gimbal)
# and the mission runner. The only folder that sees every other one.
add_library(homeward_hil_sim
  src/texture.cpp
  src/world.cpp
  src/stereo_renderer.cpp
)
add_library(homeward::hil_sim ALIAS homeward_hil_sim)
target_include_directories(homeward_hil_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(homeward_hil_sim PUBLIC homeward::common opencv_core
                                       PRIVATE opencv_imgproc homeward_warnings)

add_executable(homeward-render-bench tools/render_bench_main.cpp)
target_link_libraries(homeward-render-bench PRIVATE homeward::hil_sim opencv_imgcodecs
                                                    CLI11::CLI11 homeward_warnings)

target_sources(homeward_hil_sim PRIVATE
  src/vehicle_model.cpp
  src/quad_frame.cpp
  src/px4_airframe.cpp
  src/px4_parameter_file.cpp
  src/px4_sitl.cpp
  src/px4_sitl_config.cpp
  src/px4_sensors.cpp
  src/px4_simulator_link.cpp
  src/px4_sitl_physics.cpp
  src/gimbal_model.cpp
  src/sim_autopilot.cpp
  src/foreign_component.cpp
  src/link_faults.cpp
  src/sitl_config.cpp
  src/sitl_json.cpp
  src/sitl_companion_port.cpp
  src/ardupilot_sitl.cpp
  src/child_process.cpp
  src/shipped_file.cpp
  src/mission_plan.cpp
  src/sim_gimbal.cpp
  src/scenario.cpp
  src/bench.cpp
  src/loop_script.cpp
)
target_link_libraries(homeward_hil_sim PUBLIC homeward::drivers homeward::ipc PRIVATE spdlog::spdlog)
# ArduPilot SITL and config/ardupilot/homeward.parm are found beside the source tree.
target_compile_definitions(homeward_hil_sim PRIVATE HOMEWARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The mission runner: bench, perception and control together, and the report.
add_library(homeward_hil_mission
  src/fault_injector.cpp
  src/mission_report.cpp
  src/report_plots.cpp
  src/lockstep_mission.cpp
  src/lockstep_ports.cpp
  src/realtime_bench.cpp
  src/realtime_mission.cpp
  src/fault_matrix.cpp
  src/scripted_operator.cpp
  src/mission_judge.cpp
  src/mission_recording.cpp
  src/operator_script.cpp
)
add_library(homeward::hil_mission ALIAS homeward_hil_mission)
target_link_libraries(homeward_hil_mission
  PUBLIC homeward::hil_sim homeward::control homeward::perception homeward::gcs
  PRIVATE opencv_imgproc opencv_imgcodecs spdlog::spdlog homeward_warnings)

add_executable(homeward-mission tools/mission_main.cpp)
target_link_libraries(homeward-mission PRIVATE homeward::hil_mission CLI11::CLI11
                                               homeward_warnings)

# The control loop's real-time measurement against the scripted world (homeward-rtbench and the
# allocation test): the real loop body, drivers and iceoryx.
add_library(homeward_rt_bench STATIC src/rt_loop_bench.cpp)
add_library(homeward::rt_bench ALIAS homeward_rt_bench)
target_link_libraries(homeward_rt_bench PUBLIC homeward::hil_sim homeward::control homeward::flightlog
                                        homeward_alloc_counter PRIVATE homeward_warnings)

add_executable(homeward-rtbench tools/rtbench_main.cpp)
target_link_libraries(homeward-rtbench PRIVATE homeward::rt_bench CLI11::CLI11 spdlog::spdlog
                                               homeward_warnings)

# Flight logs read back and plotted (the report's figures from a ULog file).
add_executable(homeward-log tools/log_main.cpp)
target_link_libraries(homeward-log PRIVATE homeward::hil_mission homeward::flightlog CLI11::CLI11
                                           homeward_warnings)

add_executable(homeward-hil tools/hil_main.cpp)
target_link_libraries(homeward-hil PRIVATE homeward::hil_mission CLI11::CLI11 spdlog::spdlog
                                           homeward_warnings)
# homeward-mission --realtime starts these beside it.
add_dependencies(homeward-mission homeward-hil homeward-perception homeward-control)
