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
