add_executable(diagnostics_test diagnostics_test.cpp)
target_link_libraries(diagnostics_test PRIVATE canopy::compiler GTest::gtest_main canopy::warnings)
target_compile_definitions(diagnostics_test PRIVATE
  CANOPY_DIAGNOSTICS_DOC="${PROJECT_SOURCE_DIR}/docs/diagnostics.md")
gtest_discover_tests(diagnostics_test PROPERTIES LABELS "diagnostics;unit")
