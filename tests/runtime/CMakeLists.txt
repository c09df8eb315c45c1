find_package(GTest REQUIRED)

add_executable(canopy_runtime_tests
  engine_test.cpp
  tree_format_test.cpp
  expression_test.cpp
  blackboard_test.cpp
  tick_loop_test.cpp
  transition_log_test.cpp
  clock_test.cpp
)
target_link_libraries(canopy_runtime_tests PRIVATE
  canopy::runtime canopy::runtime_testing GTest::gtest_main canopy::warnings)
include(GoogleTest)
gtest_discover_tests(canopy_runtime_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

find_package(nlohmann_json 3.10 REQUIRED CONFIG)
target_sources(canopy_runtime_tests PRIVATE registry_test.cpp)
target_link_libraries(canopy_runtime_tests PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(canopy_runtime_tests canopy_example_nav_nodes)
target_compile_definitions(canopy_runtime_tests PRIVATE
  CANOPY_EXAMPLE_PLUGIN="$<TARGET_FILE:canopy_example_nav_nodes>"
  CANOPY_EXAMPLE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../runtime/examples/nav_nodes")
