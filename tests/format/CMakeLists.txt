# The format's small rules, read the same by every part that reads them: durations (through the
# compiler, the tree format, the agent and `canopy trace`), channel names and the node manifest
# (written by the engine's registry, read by the compiler).
add_executable(format_rules_test duration_test.cpp channel_names_test.cpp node_manifest_test.cpp)
target_link_libraries(format_rules_test PRIVATE
  canopy::format canopy::parse canopy::agent canopy::engine_testing GTest::gtest_main
  canopy::warnings)
target_compile_definitions(format_rules_test PRIVATE CANOPY_BIN="$<TARGET_FILE:canopy>")
add_dependencies(format_rules_test canopy)
gtest_discover_tests(format_rules_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
