# canopy::sim_launcher — `canopy sim` behind the command line: agent processes (posix_spawn, own
# process groups, power off/on), the fleet's state from telemetry, the live progress view and the
# run report (SVG, event log, summary). Uses canopy::sim for the world and the scenario and
# canopy::sim_telemetry for the telemetry listener; never includes Fast DDS itself.

add_library(canopy_sim_launcher STATIC
  src/agent_process.cpp
  src/fleet_monitor.cpp
  src/progress_view.cpp
  src/report_inputs.cpp
  src/run_report.cpp
  src/simulation.cpp
  src/trace_analysis.cpp)
add_library(canopy::sim_launcher ALIAS canopy_sim_launcher)
target_include_directories(canopy_sim_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_sim_launcher
  PUBLIC canopy::engine canopy::sim
  PRIVATE canopy::sim_telemetry nlohmann_json::nlohmann_json fmt::fmt canopy::warnings)
target_compile_features(canopy_sim_launcher PUBLIC cxx_std_20)
