# Inside the parse wall: checks that the hand-written TokenScanner and the
# ANTLR lexer generated from grammar/CanopyLexer.g4 agree token for token.
add_executable(token_scanner_test token_scanner_test.cpp)
target_include_directories(token_scanner_test PRIVATE ${PROJECT_SOURCE_DIR}/compiler/src/syntax/parse)
target_link_libraries(token_scanner_test PRIVATE canopy::parse canopy::grammar GTest::gtest_main
                      canopy::warnings)
target_compile_definitions(token_scanner_test PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(token_scanner_test PROPERTIES LABELS "unit;parse")
