# canopy::sim and the canopy_nav_sim plugin: maps, costmaps, planning, kinematics, following,
# battery, scenarios, telemetry (DDS domains 170-179) and every nav node in a tree on a mock clock.
add_executable(canopy_sim_unit_tests
  map_loader_test.cpp
  costmap_test.cpp
  planner_test.cpp
  motion_test.cpp
  world_scenario_test.cpp
  scenario_check_test.cpp
  simulator_test.cpp
  telemetry_test.cpp
  nav_nodes_test.cpp)
target_link_libraries(canopy_sim_unit_tests PRIVATE canopy::sim canopy::sim_telemetry canopy::dds canopy::engine fastrtps GTest::gtest_main
                                                    canopy::warnings)
add_dependencies(canopy_sim_unit_tests canopy_nav_sim)
target_compile_definitions(canopy_sim_unit_tests PRIVATE
  CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CANOPY_NAV_SIM_PLUGIN="$<TARGET_FILE:canopy_nav_sim>")
gtest_discover_tests(canopy_sim_unit_tests PROPERTIES LABELS "sim;unit" TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)
