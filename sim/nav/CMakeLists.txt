# canopy_nav_sim: the std.nav nodes (stdlib/std/nav.task) against the simulated robot of
# canopy::sim, as a node plugin an agent loads with --plugin (docs/simulator.md).
add_library(canopy_nav_sim MODULE src/nav_host.cpp src/nav_nodes.cpp)
target_link_libraries(canopy_nav_sim PRIVATE canopy::sim canopy::sim_telemetry canopy::engine canopy::warnings)
set_target_properties(canopy_nav_sim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
