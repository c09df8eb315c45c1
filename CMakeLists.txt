cmake_minimum_required(VERSION 3.25)
project(canopy VERSION 0.2.0 DESCRIPTION "Behavior trees for robot fleets, split over DDS" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(CANOPY_WERROR "Treat warnings as errors (CI builds with this on)" OFF)
option(CANOPY_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(CANOPY_TESTS "Build the tests" ON)
option(CANOPY_BENCH "Build the benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(CanopyWarnings)

find_package(fmt REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)

if(CANOPY_TESTS)
  enable_testing()
endif()

# The parts, in the order a program flows through them (docs/architecture.md). A part may use
# the parts listed before it, never one after it.
add_subdirectory(format)      # the tree, bundle and expression formats both sides share
add_subdirectory(security)    # DDS Security: keys, certificates, derived permissions
add_subdirectory(grammar)     # the .task grammar (ANTLR, generated at build time)
add_subdirectory(stdlib)      # the standard library's .task modules, embedded
add_subdirectory(compiler)    # .task -> checked, split program -> bundle
add_subdirectory(engine)      # ticks one host's tree
add_subdirectory(transport)   # the engine's channels between processes (Fast DDS)
add_subdirectory(agent)       # one host as a process: canopy-agent
add_subdirectory(sim)         # the simulated fleet: world, telemetry, nav plugin, launcher
add_subdirectory(monitor)     # the web page of a running fleet or a finished run
add_subdirectory(cli)         # the canopy program
add_subdirectory(examples/user-nodes)

# What is installed, the CMake and pkg-config packages, the .deb (docs/installing.md).
include(CanopyInstall)
include(CanopyPackaging)

if(CANOPY_TESTS)
  add_subdirectory(tests)
endif()
if(CANOPY_BENCH)
  add_subdirectory(bench)
endif()
