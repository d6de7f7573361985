cmake_minimum_required(VERSION 3.25)
project(homeward VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the real-time and perception budgets are stated for optimised code.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(HOMEWARD_WERROR "Treat compiler warnings as errors" OFF)
option(HOMEWARD_BUILD_TESTS "Build the GoogleTest suites and benchmarks" ON)
# A sanitizer for the whole tree (./homeward tsan builds one with "thread" in build-tsan).
set(HOMEWARD_SANITIZE "" CACHE STRING "Sanitizer for every target: empty, thread or address")
if(HOMEWARD_SANITIZE)
  add_compile_options(-fsanitize=${HOMEWARD_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${HOMEWARD_SANITIZE})
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(iceoryx_hoofs REQUIRED)
find_package(iceoryx_posh REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(Protobuf REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog REQUIRED)
# Ceres, the reference the hand-written estimators are held to and the alternative solver
# (refinement.solver: ceres): built where Debian's libceres-dev is present (./homeward installs
# it), left out with a notice elsewhere.
find_package(Ceres 2.0 QUIET)
if(Ceres_FOUND)
  message(STATUS "homeward: Ceres ${Ceres_VERSION} found: the Ceres reference solvers are built")
else()
  message(STATUS "homeward: Ceres not found (libceres-dev): solver: ceres is refused")
endif()
if(HOMEWARD_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark QUIET)
endif()

# One interface target carries the project's warning set, so every library opts in alike.
add_library(homeward_warnings INTERFACE)
target_compile_options(homeward_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                   -Wnon-virtual-dtor -Wold-style-cast)
if(HOMEWARD_WERROR)
  target_compile_options(homeward_warnings INTERFACE -Werror)
endif()

# Where executables and the RouDi configuration land, so tests and scripts find them.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(HOMEWARD_CONFIG_DIR ${CMAKE_SOURCE_DIR}/config)

add_subdirectory(common)
add_subdirectory(ipc)
add_subdirectory(flightlog)
add_subdirectory(drivers)
add_subdirectory(camera)
add_subdirectory(control_rt)
add_subdirectory(gcs)
add_subdirectory(perception)
add_subdirectory(hil)

if(HOMEWARD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installing on a vehicle (cmake --install, or the Debian package ./homeward package makes):
# the companion's processes and tools in bin/, their configuration in /etc/homeward, the shipped
# data (scenarios, ArduPilot parameters) in share/homeward, and the systemd units and udev and
# networkd examples of deploy/ (README, "Deploying on a vehicle").
include(GNUInstallDirs)
install(TARGETS homeward-perception homeward-control homeward-camera homeward-gcs homeward-replay
                homeward-rtbench
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES config/control.yaml config/perception.yaml config/roudi.toml
        DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/homeward)
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/homeward/config)
install(DIRECTORY deploy/ DESTINATION ${CMAKE_INSTALL_DATADIR}/homeward/deploy)
install(FILES deploy/homeward-roudi.service deploy/homeward-perception.service
              deploy/homeward-control.service
        DESTINATION lib/systemd/system)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME homeward)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "homeward developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "visual teach and repeat for multirotors: home without GPS")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # the library packages from the binaries' NEEDED entries
set(CPACK_DEBIAN_PACKAGE_DEPENDS "iceoryx")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
