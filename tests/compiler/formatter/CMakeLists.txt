# `canopy fmt`: focused layout cases, and every .task file in the repository
# (found when the tests run, so new files are covered without re-configuring)
# formatted twice, compared for idempotence, comments and AST.
add_executable(formatter_test formatter_test.cpp corpus_test.cpp)
target_link_libraries(formatter_test PRIVATE canopy::compiler GTest::gtest_main canopy::warnings)
target_compile_definitions(formatter_test PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(formatter_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "fmt")

# The command itself: exit statuses, --check, stdin, files left untouched.
add_test(NAME fmt.cli
         COMMAND ${CMAKE_COMMAND} -DCANOPY=$<TARGET_FILE:canopy>
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli -P ${CMAKE_CURRENT_SOURCE_DIR}/fmt_cli_test.cmake)
set_tests_properties(fmt.cli PROPERTIES LABELS "fmt")

# What CI enforces: the examples and the standard library are formatted.
file(GLOB_RECURSE canopy_formatted_sources CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/examples/*.task ${PROJECT_SOURCE_DIR}/stdlib/std/*.task)
add_test(NAME fmt.check_examples_stdlib COMMAND canopy fmt --check ${canopy_formatted_sources})
set_tests_properties(fmt.check_examples_stdlib PROPERTIES LABELS "fmt")

# The VS Code grammar: valid JSON, every lexer keyword highlighted, every
# regex compiles (JavaScript's engine stands in for Oniguruma).
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  add_test(NAME fmt.vscode_grammar
           COMMAND ${NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/editors/vscode/test/check-grammar.js
                   ${PROJECT_SOURCE_DIR}/grammar/CanopyLexer.g4)
  set_tests_properties(fmt.vscode_grammar PROPERTIES LABELS "fmt")
endif()
