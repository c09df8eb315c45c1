# Whole `canopy agent` processes over real DDS (labels dds and agents): a planner and robots
# compiled from programs/ with the node plugin work_nodes.cpp. Domain ids 130-159 (150: the
# crash test).

add_library(canopy_agents_work_nodes MODULE work_nodes.cpp)
target_link_libraries(canopy_agents_work_nodes PRIVATE canopy::engine canopy::dds canopy::warnings)

add_executable(canopy_agents_tests agents_test.cpp)
target_link_libraries(canopy_agents_tests PRIVATE GTest::gtest_main fmt::fmt canopy::warnings)
target_compile_definitions(canopy_agents_tests PRIVATE
  CANOPY_BIN="$<TARGET_FILE:canopy>"
  CANOPY_WORK_NODES="$<TARGET_FILE:canopy_agents_work_nodes>"
  CANOPY_AGENT_PROGRAMS="${CMAKE_CURRENT_SOURCE_DIR}/programs")
add_dependencies(canopy_agents_tests canopy canopy_agents_work_nodes)
gtest_discover_tests(canopy_agents_tests PROPERTIES LABELS "dds;agents" TIMEOUT 90
                     DISCOVERY_TIMEOUT 30)

# A SIGKILLed agent's transition log reads to its last tick (DDS domain 150).
add_executable(canopy_crash_log_tests crash_log_test.cpp)
target_link_libraries(canopy_crash_log_tests PRIVATE canopy::engine fmt::fmt GTest::gtest_main
                                                     canopy::warnings)
target_compile_definitions(canopy_crash_log_tests PRIVATE
  CANOPY_BIN="$<TARGET_FILE:canopy>"
  CANOPY_AGENT_BIN="$<TARGET_FILE:canopy-agent>"
  CANOPY_WORK_NODES="$<TARGET_FILE:canopy_agents_work_nodes>"
  CANOPY_AGENT_PROGRAMS="${CMAKE_CURRENT_SOURCE_DIR}/programs")
add_dependencies(canopy_crash_log_tests canopy canopy-agent canopy_agents_work_nodes)
gtest_discover_tests(canopy_crash_log_tests PROPERTIES LABELS "dds;agents" TIMEOUT 90
                     DISCOVERY_TIMEOUT 30)

# --network-profile's spec and file forms (no DDS).
add_executable(canopy_network_profile_tests network_profile_test.cpp)
target_link_libraries(canopy_network_profile_tests PRIVATE canopy::agent GTest::gtest_main
                                                           canopy::warnings)
gtest_discover_tests(canopy_network_profile_tests PROPERTIES LABELS "unit;agents"
                     DISCOVERY_TIMEOUT 30)

# Cut links: agents in two network namespaces joined by a veth pair that the test takes down
# and up again (DDS domains 190-191; needs root, skipped with the reason where not permitted).
add_executable(canopy_link_cut_tests link_cut_test.cpp)
target_link_libraries(canopy_link_cut_tests PRIVATE canopy::engine GTest::gtest_main
                                                    canopy::warnings)
target_compile_definitions(canopy_link_cut_tests PRIVATE
  CANOPY_BIN="$<TARGET_FILE:canopy>"
  CANOPY_WORK_NODES="$<TARGET_FILE:canopy_agents_work_nodes>"
  CANOPY_AGENT_PROGRAMS="${CMAKE_CURRENT_SOURCE_DIR}/programs")
add_dependencies(canopy_link_cut_tests canopy canopy_agents_work_nodes)
gtest_discover_tests(canopy_link_cut_tests PROPERTIES LABELS "dds;agents" TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)
