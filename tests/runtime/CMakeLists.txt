find_package(GTest REQUIRED)

add_executable(canopy_runtime_tests
  engine_test.cpp
  tree_format_test.cpp
  expression_test.cpp
  blackboard_test.cpp
)
target_link_libraries(canopy_runtime_tests PRIVATE
  canopy::runtime canopy::runtime_testing GTest::gtest_main canopy::warnings)
include(GoogleTest)
gtest_discover_tests(canopy_runtime_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
