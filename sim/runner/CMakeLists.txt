# canopy::sim_runner — `canopy test` behind the command line: a fleet program run in one
# process on virtual time (FleetRun), test files and their expectations, JUnit output. Uses the
# engine and the in-process transport for the trees, canopy::sim for the robots and
# canopy::sim_launcher for the run report, so both runners write the same report.

add_library(canopy_sim_runner STATIC
  src/expectations.cpp
  src/fleet_run.cpp
  src/test_file.cpp
  src/test_run.cpp)
add_library(canopy::sim_runner ALIAS canopy_sim_runner)
target_include_directories(canopy_sim_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_sim_runner
  PUBLIC canopy::engine canopy::sim canopy::sim_launcher
  PRIVATE canopy::transport canopy::format yaml-cpp fmt::fmt canopy::warnings)
target_compile_features(canopy_sim_runner PUBLIC cxx_std_20)
