add_executable(split_test split_test.cpp)
target_link_libraries(split_test PRIVATE canopy::compiler GTest::gtest_main canopy::warnings)
gtest_discover_tests(split_test PROPERTIES LABELS "split;unit")
