find_package(LibXml2 REQUIRED)

add_executable(btcpp_xml_test btcpp_xml_test.cpp)
target_link_libraries(btcpp_xml_test PRIVATE canopy::compiler GTest::gtest_main LibXml2::LibXml2 fmt::fmt
                      canopy::warnings)
target_compile_definitions(btcpp_xml_test PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(btcpp_xml_test PROPERTIES LABELS "export;unit")

add_executable(constant_folding_test constant_folding_test.cpp)
target_link_libraries(constant_folding_test PRIVATE canopy::compiler canopy::lower canopy::format
                      GTest::gtest_main LibXml2::LibXml2 canopy::warnings)
gtest_discover_tests(constant_folding_test PROPERTIES LABELS "export;unit")

# Standard output holds one well-formed document: a one-host program's; a program on several
# hosts is refused without -o DIR, naming its hosts (one <?xml ...?> per document, never two).
add_test(NAME export/btcpp-xml-standard-output
         COMMAND sh -c [=[
set -e
"$1" compile --emit=btcpp-xml "$2" >one.xml
test "$(grep -c '^<?xml' one.xml)" = 1
test "$(grep -c '^<root BTCPP_format="4" main_tree_to_execute="T_tpu">$' one.xml)" = 1
status=0
"$1" compile --emit=btcpp-xml "$3" >several.xml 2>several.err || status=$?
test "$status" = 2
test ! -s several.xml
grep -q 'runs on 4 hosts (tpu, r1, r2, r3).*-o DIR' several.err
]=] sh $<TARGET_FILE:canopy> ${PROJECT_SOURCE_DIR}/tests/compiler/golden/btcpp-xml/expressions.task
            ${PROJECT_SOURCE_DIR}/examples/patrol/patrol.task
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(export/btcpp-xml-standard-output PROPERTIES LABELS "export" TIMEOUT 30)
