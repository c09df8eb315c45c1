add_executable(btcpp_xml_test btcpp_xml_test.cpp)
target_link_libraries(btcpp_xml_test PRIVATE canopy::compiler GTest::gtest_main canopy::warnings)
target_compile_definitions(btcpp_xml_test PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(btcpp_xml_test PROPERTIES LABELS "export;unit")

find_package(LibXml2 REQUIRED)
add_executable(constant_folding_test constant_folding_test.cpp)
target_link_libraries(constant_folding_test PRIVATE canopy::compiler canopy::lower canopy::format
                      GTest::gtest_main LibXml2::LibXml2 canopy::warnings)
gtest_discover_tests(constant_folding_test PROPERTIES LABELS "export;unit")
