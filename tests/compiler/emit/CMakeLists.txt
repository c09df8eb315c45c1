add_executable(btcpp_xml_test btcpp_xml_test.cpp)
target_link_libraries(btcpp_xml_test PRIVATE canopy::compiler GTest::gtest_main canopy::warnings)
target_compile_definitions(btcpp_xml_test PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(btcpp_xml_test PROPERTIES LABELS "export;unit")
