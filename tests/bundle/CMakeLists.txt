add_executable(bundle_test bundle_test.cpp)
target_link_libraries(bundle_test PRIVATE canopy::lower canopy::engine canopy::transport GTest::gtest_main canopy::warnings)
target_compile_definitions(bundle_test PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(bundle_test PROPERTIES LABELS "unit;bundle")
