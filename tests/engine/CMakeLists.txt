find_package(GTest REQUIRED)

add_executable(canopy_engine_tests
  engine_test.cpp
  tree_format_test.cpp
  expression_test.cpp
  blackboard_test.cpp
  tick_loop_test.cpp
  transition_log_test.cpp
  transition_log_crash_test.cpp
  clock_test.cpp
  instance_observer_test.cpp
)
target_link_libraries(canopy_engine_tests PRIVATE
  canopy::engine canopy::engine_testing canopy::transport GTest::gtest_main canopy::warnings)
include(GoogleTest)
gtest_discover_tests(canopy_engine_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

find_package(nlohmann_json 3.10 REQUIRED CONFIG)
# A user-node plugin: the same CANOPY_REGISTER_NODE a program uses, loaded with
# NodeRegistry::loadPlugin(path) by registry_test.cpp.
find_package(Threads REQUIRED)
add_library(canopy_example_nav_nodes MODULE example_plugin/nav_nodes.cpp)
target_link_libraries(canopy_example_nav_nodes PRIVATE canopy::engine Threads::Threads canopy::warnings)
target_sources(canopy_engine_tests PRIVATE registry_test.cpp)
target_link_libraries(canopy_engine_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(canopy_engine_tests canopy_example_nav_nodes)
target_compile_definitions(canopy_engine_tests PRIVATE
  CANOPY_EXAMPLE_PLUGIN="$<TARGET_FILE:canopy_example_nav_nodes>"
  CANOPY_EXAMPLE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/example_plugin")
